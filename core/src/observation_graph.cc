#include "macrocal/observation_graph.h"

#include <algorithm>
#include <boost/graph/compressed_sparse_row_graph.hpp>
#include <boost/graph/connected_components.hpp>

namespace macrocal {

ObservationGraph::ObservationGraph(
    const PairObservations& observations, const std::vector<uint8_t>& mask,
    const std::vector<std::pair<int32_t, int32_t>>& extra)
    : num_devices_(observations.devices.size()) {
  for (int role = 0; role < 2; ++role) {
    degree_[role].assign(num_devices_, 0);
    partners_[role].assign(num_devices_, 0);
  }
  // Distinct directed pairs (source, target) of the selected rows.
  std::vector<std::pair<int32_t, int32_t>> pairs;
  pairs.reserve(observations.size());
  for (int64_t i = 0; i < observations.size(); ++i) {
    if (!mask.empty() && !mask[i]) continue;
    const int32_t s = observations.source[i];
    const int32_t t = observations.target[i];
    ++degree_[0][s];
    ++degree_[1][t];
    pairs.emplace_back(s, t);
  }
  std::sort(pairs.begin(), pairs.end());
  pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
  for (const auto& [s, t] : pairs) {
    ++partners_[0][s];
    ++partners_[1][t];
  }
  // Symmetric edge list for an undirected view in a compact CSR graph.
  std::vector<std::pair<int32_t, int32_t>> edges;
  edges.reserve(2 * (pairs.size() + extra.size()));
  for (const auto& [s, t] : pairs) {
    edges.emplace_back(s, t);
    edges.emplace_back(t, s);
  }
  for (const auto& [a, b] : extra) {
    edges.emplace_back(a, b);
    edges.emplace_back(b, a);
  }
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  using Graph =
      boost::compressed_sparse_row_graph<boost::directedS, boost::no_property,
                                         boost::no_property, boost::no_property,
                                         int32_t, int64_t>;
  Graph graph(boost::edges_are_sorted, edges.begin(), edges.end(),
              static_cast<Graph::vertices_size_type>(num_devices_));
  std::vector<int32_t> raw(num_devices_, 0);
  if (num_devices_ > 0) {
    boost::connected_components(
        graph, boost::make_iterator_property_map(
                   raw.begin(), boost::get(boost::vertex_index, graph)));
  }
  // Renumber components in order of their first device.
  std::vector<int32_t> renumber(num_devices_, -1);
  component_.assign(num_devices_, 0);
  num_components_ = 0;
  for (int32_t d = 0; d < num_devices_; ++d) {
    if (renumber[raw[d]] < 0) renumber[raw[d]] = num_components_++;
    component_[d] = renumber[raw[d]];
  }
}

std::vector<std::vector<int32_t>> ObservationGraph::Components() const {
  std::vector<std::vector<int32_t>> out(num_components_);
  for (int32_t d = 0; d < num_devices_; ++d) out[component_[d]].push_back(d);
  return out;
}

}  // namespace macrocal
