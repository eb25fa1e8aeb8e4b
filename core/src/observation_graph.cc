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
  // Distinct directed pairs (source, target) of the selected rows: the rows
  // bucketed by source (a counting sort, linear in the rows), duplicates
  // dropped with a marker per target.
  const int32_t n = num_devices_;
  std::vector<int64_t> start(static_cast<size_t>(n) + 1, 0);
  for (int64_t i = 0; i < observations.size(); ++i) {
    if (!mask.empty() && !mask[i]) continue;
    ++degree_[0][observations.source[i]];
    ++degree_[1][observations.target[i]];
    ++start[observations.source[i] + 1];
  }
  for (int32_t d = 0; d < n; ++d) start[d + 1] += start[d];
  std::vector<int32_t> target(static_cast<size_t>(start[n]));
  {
    std::vector<int64_t> at(start.begin(), start.end() - 1);
    for (int64_t i = 0; i < observations.size(); ++i) {
      if (!mask.empty() && !mask[i]) continue;
      target[at[observations.source[i]]++] = observations.target[i];
    }
  }
  std::vector<int32_t> mark(n, -1);
  std::vector<int64_t> edge_start(static_cast<size_t>(n) + 1, 0);
  for (int32_t s = 0; s < n; ++s) {
    for (int64_t e = start[s]; e < start[s + 1]; ++e) {
      const int32_t t = target[e];
      if (mark[t] == s) {
        target[e] = -1;  // a repeat of this pair
        continue;
      }
      mark[t] = s;
      ++partners_[0][s];
      ++partners_[1][t];
      ++edge_start[s + 1];
      ++edge_start[t + 1];
    }
  }
  for (const auto& [a, b] : extra) {
    ++edge_start[a + 1];
    ++edge_start[b + 1];
  }
  // Symmetric edge list, grouped by source (what the CSR graph needs).
  for (int32_t d = 0; d < n; ++d) edge_start[d + 1] += edge_start[d];
  std::vector<std::pair<int32_t, int32_t>> edges(
      static_cast<size_t>(edge_start[n]));
  {
    std::vector<int64_t> at(edge_start.begin(), edge_start.end() - 1);
    for (int32_t s = 0; s < n; ++s) {
      for (int64_t e = start[s]; e < start[s + 1]; ++e) {
        const int32_t t = target[e];
        if (t < 0) continue;
        edges[at[s]++] = {s, t};
        edges[at[t]++] = {t, s};
      }
    }
    for (const auto& [a, b] : extra) {
      edges[at[a]++] = {a, b};
      edges[at[b]++] = {b, a};
    }
  }
  std::vector<int32_t>().swap(target);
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
