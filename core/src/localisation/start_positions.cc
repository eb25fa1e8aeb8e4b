#include "localisation/start_positions.h"

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <algorithm>
#include <boost/graph/adjacency_list.hpp>
#include <boost/graph/dijkstra_shortest_paths.hpp>
#include <cmath>
#include <limits>
#include <map>
#include <queue>
#include <utility>

#include "macrocal/calibration.h"
#include "macrocal/number_format.h"

namespace macrocal::localisation_internal {
namespace {

struct Neighbour {
  int32_t device;
  double distance;
};

std::vector<std::vector<Neighbour>> Adjacency(
    const std::vector<PairDistance>& pairs, int32_t num_devices) {
  std::vector<std::vector<Neighbour>> adj(static_cast<size_t>(num_devices));
  for (const PairDistance& p : pairs) {
    adj[p.a].push_back({p.b, p.distance});
    adj[p.b].push_back({p.a, p.distance});
  }
  return adj;
}

bool Placed(const std::vector<double>& pos, int dim, int32_t d) {
  return std::isfinite(pos[static_cast<size_t>(d) * dim]);
}

// Linear multilateration: subtracting the first range equation from the
// others, 2 (q_j − q_0)ᵀ p = |q_j|² − |q_0|² − r_j² + r_0². False when the
// placed neighbours do not span the space.
bool Multilaterate(const std::vector<Neighbour>& placed,
                   const std::vector<double>& pos, int dim, double* out) {
  const int m = static_cast<int>(placed.size());
  Eigen::MatrixXd a(m - 1, dim);
  Eigen::VectorXd b(m - 1);
  auto q = [&](int j) {
    return Eigen::Map<const Eigen::VectorXd>(
        &pos[static_cast<size_t>(placed[j].device) * dim], dim);
  };
  const Eigen::VectorXd q0 = q(0);
  const double r0 = placed[0].distance;
  for (int j = 1; j < m; ++j) {
    const Eigen::VectorXd qj = q(j);
    a.row(j - 1) = 2 * (qj - q0).transpose();
    b(j - 1) = qj.squaredNorm() - q0.squaredNorm() -
               placed[j].distance * placed[j].distance + r0 * r0;
  }
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(a);
  qr.setThreshold(1e-9);
  if (qr.rank() < dim) return false;
  const Eigen::VectorXd p = qr.solve(b);
  if (!p.allFinite()) return false;
  for (int k = 0; k < dim; ++k) out[k] = p(k);
  return true;
}

// Places every device reachable from the anchors (see the header).
std::vector<double> MultilaterationStart(const std::vector<PairDistance>& pairs,
                                         int32_t n, int dim,
                                         const std::vector<double>& known) {
  std::vector<double> pos = known;
  const auto adj = Adjacency(pairs, n);
  std::vector<int> placed_neighbours(static_cast<size_t>(n), 0);
  for (int32_t d = 0; d < n; ++d) {
    if (!Placed(pos, dim, d)) continue;
    for (const Neighbour& nb : adj[d]) ++placed_neighbours[nb.device];
  }
  // Max-heap on (placed neighbours, −device), lazily updated.
  std::priority_queue<std::pair<int, int32_t>> queue;
  for (int32_t d = 0; d < n; ++d) {
    if (!Placed(pos, dim, d) && placed_neighbours[d] > 0)
      queue.push({placed_neighbours[d], -d});
  }
  std::vector<int32_t> deferred;
  auto place = [&](int32_t d, const double* p) {
    for (int k = 0; k < dim; ++k) pos[static_cast<size_t>(d) * dim + k] = p[k];
    for (const Neighbour& nb : adj[d]) {
      if (Placed(pos, dim, nb.device)) continue;
      queue.push({++placed_neighbours[nb.device], -nb.device});
    }
  };
  // Next to its placed neighbours, at its mean range in a direction fixed
  // by its index (the refinement moves it).
  auto place_near_neighbours = [&](int32_t e) {
    double centre[3] = {0, 0, 0}, range = 0, p[3];
    int m = 0;
    for (const Neighbour& nb : adj[e]) {
      if (!Placed(pos, dim, nb.device)) continue;
      for (int k = 0; k < dim; ++k)
        centre[k] += pos[static_cast<size_t>(nb.device) * dim + k];
      range += nb.distance;
      ++m;
    }
    if (m == 0) return false;
    const double angle = 2.399963229728653 * e;  // golden angle
    const double direction[3] = {std::cos(angle), std::sin(angle),
                                 std::cos(0.5 * angle)};
    for (int k = 0; k < dim; ++k)
      p[k] = centre[k] / m + range / m * direction[k];
    place(e, p);
    return true;
  };
  std::vector<uint8_t> tried(static_cast<size_t>(n), 0);
  while (true) {
    while (!queue.empty()) {
      const auto [count, minus_d] = queue.top();
      queue.pop();
      const int32_t d = -minus_d;
      if (Placed(pos, dim, d) || count != placed_neighbours[d]) continue;
      std::vector<Neighbour> placed;
      for (const Neighbour& nb : adj[d]) {
        if (Placed(pos, dim, nb.device)) placed.push_back(nb);
      }
      double p[3];
      if (count >= dim + 1 && Multilaterate(placed, pos, dim, p)) {
        place(d, p);
      } else if (!tried[d]) {
        tried[d] = 1;
        deferred.push_back(d);
      }
    }
    // Nothing left with enough placed neighbours: the first deferred device
    // that is still unplaced goes next to its neighbours, which may let
    // others be multilaterated.
    bool placed_one = false;
    while (!deferred.empty() && !placed_one) {
      const int32_t e = deferred.front();
      deferred.erase(deferred.begin());
      if (!Placed(pos, dim, e)) placed_one = place_near_neighbours(e);
    }
    if (!placed_one) break;
  }
  return pos;
}

// Classical MDS of one component on shortest-path distances. False when
// some of its devices are not joined by pairs with a distance.
bool MdsComponent(const std::vector<PairDistance>& pairs,
                  const std::vector<int32_t>& devices, int dim,
                  const std::vector<double>& known, std::vector<double>* pos) {
  const int m = static_cast<int>(devices.size());
  std::map<int32_t, int> local;
  for (int i = 0; i < m; ++i) local[devices[i]] = i;
  using Graph =
      boost::adjacency_list<boost::vecS, boost::vecS, boost::undirectedS,
                            boost::no_property,
                            boost::property<boost::edge_weight_t, double>>;
  Graph g(static_cast<size_t>(m));
  for (const PairDistance& p : pairs) {
    auto ia = local.find(p.a), ib = local.find(p.b);
    if (ia == local.end() || ib == local.end()) continue;
    boost::add_edge(ia->second, ib->second, p.distance, g);
  }
  Eigen::MatrixXd d2(m, m);
  std::vector<double> dist(static_cast<size_t>(m));
  for (int s = 0; s < m; ++s) {
    boost::dijkstra_shortest_paths(
        g, static_cast<size_t>(s),
        boost::distance_map(boost::make_iterator_property_map(
            dist.begin(), boost::get(boost::vertex_index, g))));
    for (int t = 0; t < m; ++t) {
      if (!std::isfinite(dist[t]) ||
          dist[t] == std::numeric_limits<double>::max()) {
        return false;
      }
      d2(s, t) = dist[t] * dist[t];
    }
  }
  // B = −½ J D² J, J = I − 11ᵀ/m; coordinates from its top eigenpairs.
  const Eigen::VectorXd row_mean = d2.rowwise().mean();
  const double all_mean = row_mean.mean();
  Eigen::MatrixXd b(m, m);
  for (int s = 0; s < m; ++s) {
    for (int t = 0; t < m; ++t)
      b(s, t) = -0.5 * (d2(s, t) - row_mean(s) - row_mean(t) + all_mean);
  }
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(b);
  Eigen::MatrixXd x(dim, m);
  for (int k = 0; k < dim; ++k) {
    const int e = m - 1 - k;
    const double lambda = std::max(0.0, eig.eigenvalues()(e));
    x.row(k) = std::sqrt(lambda) * eig.eigenvectors().col(e).transpose();
  }
  // Map onto the anchors: the best similarity, trying the mirror image too.
  std::vector<int> anchor_columns;
  for (int i = 0; i < m; ++i) {
    if (std::isfinite(known[static_cast<size_t>(devices[i]) * dim]))
      anchor_columns.push_back(i);
  }
  const int k = static_cast<int>(anchor_columns.size());
  Eigen::MatrixXd src(dim, k), dst(dim, k);
  for (int j = 0; j < k; ++j) {
    src.col(j) = x.col(anchor_columns[j]);
    for (int a = 0; a < dim; ++a)
      dst(a, j) =
          known[static_cast<size_t>(devices[anchor_columns[j]]) * dim + a];
  }
  Eigen::MatrixXd best;
  double best_misfit = std::numeric_limits<double>::infinity();
  for (int mirror = 0; mirror < 2; ++mirror) {
    Eigen::MatrixXd s = src, all = x;
    if (mirror) {
      s.row(0) *= -1;
      all.row(0) *= -1;
    }
    const Eigen::MatrixXd t = Eigen::umeyama(s, dst, true);
    const Eigen::MatrixXd mapped = (t.topLeftCorner(dim, dim) * all).colwise() +
                                   t.topRightCorner(dim, 1).col(0);
    double misfit = 0;
    for (int j = 0; j < k; ++j)
      misfit += (mapped.col(anchor_columns[j]) - dst.col(j)).squaredNorm();
    if (mapped.allFinite() && misfit < best_misfit) {
      best_misfit = misfit;
      best = mapped;
    }
  }
  if (best.size() == 0) return false;
  for (int i = 0; i < m; ++i) {
    if (std::isfinite(known[static_cast<size_t>(devices[i]) * dim])) continue;
    for (int a = 0; a < dim; ++a)
      (*pos)[static_cast<size_t>(devices[i]) * dim + a] = best(a, i);
  }
  return true;
}

}  // namespace

Result<StartPositions> FindStartPositions(
    const std::vector<PairDistance>& pairs,
    const std::vector<std::vector<int32_t>>& components, int dim,
    const std::vector<double>& known) {
  const int32_t n = static_cast<int32_t>(known.size() / dim);
  StartPositions lateration;
  lateration.method = "multilateration";
  lateration.position = MultilaterationStart(pairs, n, dim, known);
  double lateration_affine[2] = {1, 0};
  lateration.cost = RefinePositions(pairs, dim, known, &lateration.position,
                                    lateration_affine);

  StartPositions mds;
  mds.method = "MDS";
  mds.position = known;
  bool mds_done = true;
  for (const std::vector<int32_t>& c : components) {
    int32_t to_place = 0;
    for (int32_t d : c)
      to_place += !std::isfinite(known[static_cast<size_t>(d) * dim]);
    if (to_place == 0) continue;
    if (c.size() <= static_cast<size_t>(dim)) {
      mds_done = false;  // too few devices for a D-dimensional embedding
      continue;
    }
    if (c.size() > static_cast<size_t>(kMaxMdsDevices)) {
      mds_done = false;
      continue;
    }
    mds_done &= MdsComponent(pairs, c, dim, known, &mds.position);
  }
  std::string mds_text = "MDS not used (a component has over " +
                         std::to_string(kMaxMdsDevices) +
                         " devices, or is joined only through pairs without "
                         "a distance)";
  double mds_affine[2] = {1, 0};
  if (mds_done) {
    mds.cost = RefinePositions(pairs, dim, known, &mds.position, mds_affine);
    mds_text = "MDS " + FormatSignificant(mds.cost, 4);
  }
  StartPositions& best =
      mds_done && mds.cost < lateration.cost ? mds : lateration;
  best.notes.push_back(
      "positions: start by " + best.method +
      ", refined by Levenberg-Marquardt; "
      "sum of squared range misfits after refinement: multilateration " +
      FormatSignificant(lateration.cost, 4) + ", " + mds_text);
  // The anchors set the scale: a map of the ranges far from 1 is most
  // likely positions in another unit than the truth.
  const double scale = &best == &mds ? mds_affine[0] : lateration_affine[0];
  if (!(scale > 0.2 && scale < 5)) {
    best.notes.push_back(
        "positions: the distances between the positions are about " +
        FormatSignificant(scale, 3) +
        " times the readings' distances (the start's fit of one scale to "
        "all ranges): check that the positions file is in the unit of the "
        "truth");
  }
  return std::move(best);
}

}  // namespace macrocal::localisation_internal
