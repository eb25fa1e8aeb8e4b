#include "localisation/geometry_checks.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <random>
#include <set>

namespace macrocal::localisation_internal {
namespace {

bool Known(const std::vector<double>& known, int dim, int32_t d) {
  return std::isfinite(known[static_cast<size_t>(d) * dim]);
}

std::string List(const std::vector<std::string>& names, size_t total) {
  std::string out;
  for (size_t i = 0; i < names.size(); ++i) out += (i ? ", " : "") + names[i];
  if (total > names.size()) {
    out += " and " + std::to_string(total - names.size()) + " more";
  }
  return out;
}

}  // namespace

Status CheckAnchors(const std::vector<std::vector<int32_t>>& components,
                    const DeviceRegistry& devices, int dim,
                    const std::vector<double>& known) {
  for (const std::vector<int32_t>& c : components) {
    if (c.size() < 2) continue;  // a device in no pair: nothing to place
    std::vector<int32_t> anchors;
    for (int32_t d : c) {
      if (Known(known, dim, d)) anchors.push_back(d);
    }
    if (anchors.size() == c.size()) continue;
    int rank = 0;
    if (anchors.size() >= 2) {
      Eigen::MatrixXd x(dim, anchors.size());
      for (size_t j = 0; j < anchors.size(); ++j) {
        for (int a = 0; a < dim; ++a)
          x(a, j) = known[static_cast<size_t>(anchors[j]) * dim + a];
      }
      const Eigen::VectorXd centre = x.rowwise().mean();
      x.colwise() -= centre;
      Eigen::JacobiSVD<Eigen::MatrixXd> svd(x);
      const Eigen::VectorXd sv = svd.singularValues();
      const double top = sv.size() ? sv(0) : 0.0;
      for (Eigen::Index k = 0; k < sv.size(); ++k) rank += sv(k) > 1e-9 * top;
    }
    if (rank == dim) continue;
    std::vector<std::string> names;
    for (size_t j = 0; j < anchors.size() && j < 6; ++j)
      names.push_back(devices.name(anchors[j]));
    std::string what;
    if (anchors.empty()) {
      what =
          "has no anchor: moving all its positions together (a "
          "translation, a rotation) changes no distance";
    } else if (rank == 0) {
      what = "has " +
             std::string(anchors.size() == 1 ? "1 anchor ("
                                             : "anchors at one point (") +
             List(names, anchors.size()) +
             "): rotating the other positions about it changes no distance";
    } else {
      what = "has " + std::to_string(anchors.size()) + " anchors (" +
             List(names, anchors.size()) + ") " +
             (dim == 2 ? "on one line" : "on one line or plane") +
             ": reflecting (or turning) the other positions about it "
             "changes no distance";
    }
    const std::string need = dim == 2 ? "at least 3 anchors not on one line"
                                      : "at least 4 anchors not on one plane";
    return Status(
        StatusCode::kUnidentifiable,
        "positions: the connected component of " + std::to_string(c.size()) +
            " devices with " + devices.name(c.front()) + " " + what +
            ", so the positions of its " +
            std::to_string(c.size() - anchors.size()) +
            (anchors.empty() ? " devices" : " other devices") +
            " are not determined; " + std::to_string(dim) +
            "-D localisation needs " + need +
            " in every connected component (add them to the positions file)",
        names);
  }
  return Status::Ok();
}

std::vector<std::string> RigidityNotes(const std::vector<PairDistance>& pairs,
                                       const DeviceRegistry& devices, int dim,
                                       const std::vector<double>& known) {
  const int32_t n = devices.size();
  std::vector<int32_t> column(static_cast<size_t>(n), -1);
  std::vector<int32_t> free_devices;
  std::vector<std::set<int32_t>> neighbours(static_cast<size_t>(n));
  for (const PairDistance& p : pairs) {
    neighbours[p.a].insert(p.b);
    neighbours[p.b].insert(p.a);
  }
  for (int32_t d = 0; d < n; ++d) {
    if (Known(known, dim, d) || neighbours[d].empty()) continue;
    column[d] = static_cast<int32_t>(free_devices.size());
    free_devices.push_back(d);
  }
  std::vector<std::string> notes;
  const int32_t m = static_cast<int32_t>(free_devices.size());
  int64_t flips = 0;
  std::vector<std::string> flip_names;
  for (int32_t d : free_devices) {
    if (static_cast<int>(neighbours[d].size()) == dim) {
      if (++flips <= 5) flip_names.push_back(devices.name(d));
    }
  }
  if (m == 0) return notes;
  if (m > kMaxRigidityDevices) {
    notes.push_back("positions: rigidity not computed for " +
                    std::to_string(m) + " devices to place (over " +
                    std::to_string(kMaxRigidityDevices) +
                    "); the fit's rank check still reports what it cannot "
                    "determine");
  } else {
    // Generic positions: anchors where they are, the others uniform in the
    // anchors' bounding box (seeded: the same note every run).
    Eigen::VectorXd lo = Eigen::VectorXd::Constant(dim, 0.0);
    Eigen::VectorXd hi = Eigen::VectorXd::Constant(dim, 1.0);
    bool first = true;
    for (int32_t d = 0; d < n; ++d) {
      if (!Known(known, dim, d)) continue;
      for (int a = 0; a < dim; ++a) {
        const double v = known[static_cast<size_t>(d) * dim + a];
        lo(a) = first ? v : std::min(lo(a), v);
        hi(a) = first ? v : std::max(hi(a), v);
      }
      first = false;
    }
    for (int a = 0; a < dim; ++a) {
      if (!(hi(a) > lo(a))) hi(a) = lo(a) + 1;
    }
    std::mt19937_64 random(2002);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    std::vector<double> p = known;
    for (int32_t d : free_devices) {
      for (int a = 0; a < dim; ++a) {
        p[static_cast<size_t>(d) * dim + a] =
            lo(a) + (hi(a) - lo(a)) * unit(random);
      }
    }
    const int cols = m * dim;
    Eigen::MatrixXd normal = Eigen::MatrixXd::Zero(cols, cols);
    Eigen::VectorXd row(2 * dim);
    for (const PairDistance& pd : pairs) {
      const int32_t ends[2] = {pd.a, pd.b};
      Eigen::VectorXd delta(dim);
      for (int a = 0; a < dim; ++a) {
        delta(a) = p[static_cast<size_t>(pd.a) * dim + a] -
                   p[static_cast<size_t>(pd.b) * dim + a];
      }
      const double length = delta.norm();
      if (!(length > 0)) continue;
      delta /= length;
      for (int e = 0; e < 2; ++e) {
        if (column[ends[e]] < 0) continue;
        for (int f = 0; f < 2; ++f) {
          if (column[ends[f]] < 0) continue;
          const double sign = e == f ? 1.0 : -1.0;
          normal.block(column[ends[e]] * dim, column[ends[f]] * dim, dim,
                       dim) += sign * delta * delta.transpose();
        }
      }
    }
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(normal);
    const double top = std::max(eig.eigenvalues().maxCoeff(), 1e-300);
    std::vector<uint8_t> moves(static_cast<size_t>(m), 0);
    int64_t null = 0;
    for (int e = 0; e < cols; ++e) {
      if (eig.eigenvalues()(e) > 1e-10 * top) continue;
      ++null;
      const Eigen::VectorXd v = eig.eigenvectors().col(e);
      for (int j = 0; j < m; ++j) {
        if (v.segment(j * dim, dim).norm() > 1e-6) moves[j] = 1;
      }
    }
    if (null == 0) {
      notes.push_back(
          "positions: the observed pairs fix all " + std::to_string(m) +
          " positions to estimate, given the anchors (the graph with its "
          "anchors is rigid: rank " +
          std::to_string(cols) + " of " + std::to_string(cols) +
          " coordinates at generic positions)");
    } else {
      std::vector<std::string> names;
      int64_t count = 0;
      for (int j = 0; j < m; ++j) {
        if (moves[j] && ++count <= 5)
          names.push_back(devices.name(free_devices[j]));
      }
      notes.push_back(
          "positions: the graph with its anchors is not rigid: " +
          std::to_string(null) + " of " + std::to_string(cols) +
          " coordinate directions change no distance, moving " +
          std::to_string(count) + " device(s) (" + List(names, count) +
          "); a device needs distances to at least " + std::to_string(dim + 1) +
          " devices that are themselves fixed. Their positions come out "
          "unidentified");
    }
  }
  if (flips > 0) {
    notes.push_back(
        "positions: " + std::to_string(flips) + " device(s) (" +
        List(flip_names, flips) + ") have only " + std::to_string(dim) +
        " neighbours: each is fixed locally but has a mirror position that "
        "fits its distances as well; the fit keeps the one nearest its start");
  }
  return notes;
}

std::vector<std::string> RedundancyNotes(const PairObservations& obs, int dim,
                                         const std::vector<double>& known,
                                         int unknowns) {
  std::set<std::pair<int32_t, int32_t>> directed;
  for (int64_t i = 0; i < obs.size(); ++i) {
    if (obs.source[i] != obs.target[i])
      directed.emplace(obs.source[i], obs.target[i]);
  }
  std::vector<int64_t> count(static_cast<size_t>(obs.devices.size()), 0);
  for (const auto& [s, t] : directed) {
    ++count[s];
    ++count[t];
  }
  std::vector<std::string> names;
  int64_t weak = 0;
  for (int32_t d = 0; d < obs.devices.size(); ++d) {
    if (Known(known, dim, d) || count[d] == 0 || count[d] > unknowns) continue;
    if (++weak <= 5) names.push_back(obs.devices.name(d));
  }
  if (weak == 0) return {};
  return {"positions: " + std::to_string(weak) + " device(s) (" +
          List(names, weak) + ") are in no more directed pairs than their " +
          std::to_string(unknowns) +
          " unknowns (coordinates and calibration parameters): nothing in "
          "the data checks their positions, which noise can move far "
          "whatever their σ says; more partners, or priors on their "
          "parameters, would help"};
}

}  // namespace macrocal::localisation_internal
