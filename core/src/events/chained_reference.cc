#include "events/chained_reference.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "macrocal/number_format.h"
#include "macrocal/observation_graph.h"

namespace macrocal {
namespace {

// Relative eigenvalue below which a device's own parameters are taken to be
// inseparable on the events it shares with its parent (unit-scaled).
constexpr double kRankTolerance = 1e-10;
constexpr size_t kNamesShown = 5;

struct Edge {
  std::vector<int64_t> pairs;  // indices into EventPairs
};

using EdgeKey = std::pair<int32_t, int32_t>;

EdgeKey Key(int32_t a, int32_t b) { return {std::min(a, b), std::max(a, b)}; }

// The model's NormalizeGauge on one component, then every held parameter
// back at its held value: a held parameter is a convention the device's
// readings cannot separate from its other parameters, so the device's
// estimated parameters absorb the move (least squares over its readings,
// exact when the held direction is invisible) and no calibrated reading
// changes.
void NormalizeKeepingHeld(const EventModel& model, const EventObservations& obs,
                          const ReadingRows& rows,
                          const std::vector<int32_t>& devices,
                          ParameterValues* values) {
  const int k = rows.num_slots();
  std::map<int32_t, std::vector<std::pair<int, double>>> held;
  for (int32_t d : devices) {
    for (int t = 0; t < k; ++t) {
      const int s = rows.slots[t];
      if (values->status(d, s) == ParameterStatus::kHeld) {
        held[d].push_back({t, values->value(d, s)});
      }
    }
  }
  model.NormalizeGauge(obs.devices, devices, values);
  if (held.empty()) return;
  std::map<int32_t, std::vector<int64_t>> readings;
  for (int64_t i = 0; i < obs.size(); ++i) {
    if (held.count(obs.device[i])) readings[obs.device[i]].push_back(i);
  }
  for (const auto& [d, slots_held] : held) {
    std::vector<int> free;
    for (int t = 0; t < k; ++t) {
      if (values->status(d, rows.slots[t]) == ParameterStatus::kEstimated) {
        free.push_back(t);
      }
    }
    const std::vector<int64_t>& mine = readings[d];
    const int m = static_cast<int>(free.size());
    Eigen::MatrixXd a(static_cast<Eigen::Index>(mine.size()), m);
    Eigen::VectorXd b(static_cast<Eigen::Index>(mine.size()));
    for (size_t r = 0; r < mine.size(); ++r) {
      const double* row = &rows.coefficients[static_cast<size_t>(mine[r]) * k];
      const double w = std::sqrt(obs.weight_of(mine[r]));
      double change = 0;
      for (const auto& [t, value] : slots_held) {
        change += row[t] * (value - values->value(d, rows.slots[t]));
      }
      b(static_cast<Eigen::Index>(r)) = -w * change;
      for (int f = 0; f < m; ++f) {
        a(static_cast<Eigen::Index>(r), f) = w * row[free[f]];
      }
    }
    for (const auto& [t, value] : slots_held) {
      values->value(d, rows.slots[t]) = value;
    }
    if (m == 0 || mine.empty()) continue;
    const Eigen::VectorXd x = a.completeOrthogonalDecomposition().solve(b);
    for (int f = 0; f < m; ++f) values->value(d, rows.slots[free[f]]) += x(f);
  }
}

}  // namespace

Result<CalibrationResult> FitChainedReference(
    const EventModel& model, const EventObservations& obs,
    const EventPairs& pairs, const CalibrationOptions& options) {
  if (model.nonlinear()) {
    return InvalidArgument(
        "the chained reference method needs a model linear in its "
        "parameters");
  }
  if (!options.priors.empty()) {
    return InvalidArgument(
        "priors are not available with the chained reference method (the "
        "joint method takes them)");
  }
  if (options.loss != Loss::kSquared) {
    return InvalidArgument(
        "robust losses are not available with the chained reference method "
        "(the joint method takes them)");
  }
  const auto& specs = model.parameters();
  const int slots = model.num_parameters();
  const int32_t n = obs.devices.size();
  const std::string kind = model.device_kind();
  CalibrationResult result;
  result.method = options.method;
  result.gauge_policy = options.gauge;
  result.loss = options.loss;
  std::vector<double> defaults;
  for (const auto& s : specs) defaults.push_back(s.default_value);
  ParameterValues& values = result.values;
  values = ParameterValues(n, defaults);
  // Fixed by the model, held by the user, free.
  std::vector<uint8_t> fixed(static_cast<size_t>(n) * slots, 0);
  for (int s : model.constraints().fixed_slots) {
    for (int32_t d = 0; d < n; ++d)
      fixed[static_cast<size_t>(d) * slots + s] = 1;
  }
  for (const HeldParameter& h : options.hold) {
    const int32_t only = h.device.empty() ? -1 : obs.devices.Find(h.device);
    if (!h.device.empty() && only < 0) {
      return Status(StatusCode::kNotFound, "hold: device '" + h.device +
                                               "' is not in the observations");
    }
    const int slot = h.parameter.empty() ? -1 : model.SlotIndex(h.parameter);
    if (!h.parameter.empty() && slot < 0) {
      return InvalidArgument("hold: model '" + model.name() +
                             "' has no parameter '" + h.parameter + "'");
    }
    for (int32_t d = 0; d < n; ++d) {
      if (only >= 0 && d != only) continue;
      for (int s = 0; s < slots; ++s) {
        if (slot >= 0 && s != slot) continue;
        fixed[static_cast<size_t>(d) * slots + s] = 2;
        values.value(d, s) = std::isnan(h.value) ? defaults[s] : h.value;
      }
    }
  }
  for (int32_t d = 0; d < n; ++d) {
    for (int s = 0; s < slots; ++s) {
      const uint8_t f = fixed[static_cast<size_t>(d) * slots + s];
      values.set_status(d, s,
                        f == 1   ? ParameterStatus::kFixed
                        : f == 2 ? ParameterStatus::kAnchored
                                 : ParameterStatus::kUnidentified);
    }
  }
  ReadingRows rows;
  if (Status s = model.LinearizeReadings(obs, values, &rows); !s.ok()) return s;
  const int k = rows.num_slots();
  const double c = model.reading_coefficient();
  std::vector<uint8_t> in_gauge(slots, 0);
  for (const GaugeDirection& g : model.declared_gauge()) {
    for (int s = 0; s < slots; ++s) in_gauge[s] |= g.coefficients[s] != 0;
  }

  std::map<EdgeKey, Edge> edges;
  std::vector<std::vector<int32_t>> neighbours(n);
  std::vector<int64_t> readings(n, 0);
  for (int64_t i = 0; i < obs.size(); ++i) ++readings[obs.device[i]];
  for (int64_t p = 0; p < pairs.pairs.size(); ++p) {
    const int32_t a = pairs.pairs.source[p], b = pairs.pairs.target[p];
    Edge& e = edges[Key(a, b)];
    if (e.pairs.empty()) {
      neighbours[a].push_back(b);
      neighbours[b].push_back(a);
    }
    e.pairs.push_back(p);
  }
  const auto shared = [&](int32_t a, int32_t b) {
    return edges[Key(a, b)].pairs.size();
  };
  const auto by_id = [&](int32_t a, int32_t b) {
    return obs.devices.name(a) < obs.devices.name(b);
  };
  const int32_t wanted =
      options.reference.empty() ? -1 : obs.devices.Find(options.reference);
  if (!options.reference.empty() && wanted < 0) {
    return Status(StatusCode::kNotFound, "reference " + kind + " '" +
                                             options.reference +
                                             "' is not in the observations");
  }
  const ObservationGraph graph(pairs.pairs);
  std::vector<int32_t> hops(n, -1);
  std::vector<std::string> held_names;
  int64_t held_count = 0;
  std::string held_example;
  int32_t max_hops = 0;
  int64_t gauge_fixed = 0;  // parameters the gauge set, before sum-to-zero
  for (const std::vector<int32_t>& devices : graph.Components()) {
    if (devices.size() < 2) continue;
    int32_t ref = -1;
    for (int32_t d : devices) {
      if (d == wanted) ref = d;
    }
    for (int32_t d : devices) {
      if (wanted >= 0 && ref == wanted) break;
      if (ref < 0 || readings[d] > readings[ref] ||
          (readings[d] == readings[ref] && by_id(d, ref))) {
        ref = d;
      }
    }
    ComponentGauge cg;
    cg.component = graph.component()[ref];
    cg.num_devices = static_cast<int32_t>(devices.size());
    cg.reference = obs.devices.name(ref);
    for (const GaugeDirection& g : model.declared_gauge()) {
      cg.directions.push_back(g.description);
    }
    for (int s = 0; s < slots; ++s) {
      if (values.status(ref, s) != ParameterStatus::kUnidentified) continue;
      values.set_status(ref, s,
                        in_gauge[s] ? ParameterStatus::kGaugeFixed
                                    : ParameterStatus::kDefault);
      if (in_gauge[s]) {
        cg.pinned.push_back(specs[s].name + "[" + cg.reference + "] = " +
                            FormatSignificant(values.value(ref, s), 6));
      }
    }
    hops[ref] = 0;
    std::vector<int32_t> frontier = {ref};
    while (!frontier.empty()) {
      std::vector<int32_t> next;
      for (int32_t f : frontier) {
        for (int32_t q : neighbours[f]) {
          if (hops[q] < 0) {
            hops[q] = hops[f] + 1;
            next.push_back(q);
          }
        }
      }
      std::sort(next.begin(), next.end(), by_id);
      for (int32_t q : next) {
        max_hops = std::max(max_hops, hops[q]);
        int32_t parent = -1;
        for (int32_t f : neighbours[q]) {
          if (hops[f] != hops[q] - 1) continue;
          if (parent < 0 || shared(f, q) > shared(parent, q) ||
              (shared(f, q) == shared(parent, q) && by_id(f, parent))) {
            parent = f;
          }
        }
        // The device's free slots (positions in `rows.slots`).
        std::vector<int> free;
        for (int t = 0; t < k; ++t) {
          if (values.status(q, rows.slots[t]) ==
              ParameterStatus::kUnidentified) {
            free.push_back(t);
          }
        }
        const int m = static_cast<int>(free.size());
        Eigen::MatrixXd normal = Eigen::MatrixXd::Zero(m, m);
        Eigen::VectorXd rhs = Eigen::VectorXd::Zero(m);
        for (int64_t p : edges[Key(parent, q)].pairs) {
          const bool q_second = pairs.pairs.target[p] == q;
          const int64_t iq = q_second ? pairs.second[p] : pairs.first[p];
          const int64_t ip = q_second ? pairs.first[p] : pairs.second[p];
          // c_q(θ_q) = c_p, both relative to the parent's reading.
          double target = rows.offset[ip] - rows.offset[iq];
          if (c != 0) target -= c * obs.value[iq].Minus(obs.value[ip]);
          for (int t = 0; t < k; ++t) {
            const int s = rows.slots[t];
            target += rows.coefficients[static_cast<size_t>(ip) * k + t] *
                      values.value(parent, s);
            if (values.status(q, s) != ParameterStatus::kUnidentified) {
              target -= rows.coefficients[static_cast<size_t>(iq) * k + t] *
                        values.value(q, s);
            }
          }
          const double wa = obs.weight_of(iq), wb = obs.weight_of(ip);
          const double w = wa * wb / (wa + wb);
          for (int a = 0; a < m; ++a) {
            const double xa =
                rows.coefficients[static_cast<size_t>(iq) * k + free[a]];
            rhs(a) += w * xa * target;
            for (int b = 0; b < m; ++b) {
              normal(a, b) +=
                  w * xa *
                  rows.coefficients[static_cast<size_t>(iq) * k + free[b]];
            }
          }
        }
        // Unit-scaled; inseparable parameters held (later-declared first,
        // or those marked hold_first).
        std::vector<int> keep;
        for (int a = 0; a < m; ++a) {
          if (normal(a, a) > 0) {
            keep.push_back(a);
          } else {
            values.set_status(q, rows.slots[free[a]], ParameterStatus::kHeld);
          }
        }
        for (bool again = true; again && !keep.empty();) {
          again = false;
          const int r = static_cast<int>(keep.size());
          Eigen::MatrixXd scaled(r, r);
          for (int a = 0; a < r; ++a) {
            for (int b = 0; b < r; ++b) {
              scaled(a, b) = normal(keep[a], keep[b]) /
                             std::sqrt(normal(keep[a], keep[a]) *
                                       normal(keep[b], keep[b]));
            }
          }
          Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(scaled);
          if (eig.eigenvalues()(0) >=
              kRankTolerance * std::max(1.0, eig.eigenvalues().maxCoeff())) {
            break;
          }
          const Eigen::VectorXd z = eig.eigenvectors().col(0);
          const double zmax = z.cwiseAbs().maxCoeff();
          int pick = -1;
          for (int a = r - 1; a >= 0; --a) {
            if (std::abs(z(a)) <= 0.1 * zmax) continue;
            const bool first = specs[rows.slots[free[keep[a]]]].hold_first;
            if (pick < 0 ||
                (first && !specs[rows.slots[free[keep[pick]]]].hold_first)) {
              pick = a;
            }
          }
          const int slot = rows.slots[free[keep[pick]]];
          values.set_status(q, slot, ParameterStatus::kHeld);
          if (++held_count <= static_cast<int64_t>(kNamesShown)) {
            held_names.push_back(specs[slot].name + "[" + obs.devices.name(q) +
                                 "]");
          }
          if (held_example.empty()) {
            held_example = "the events " + obs.devices.name(q) +
                           " shares with " + obs.devices.name(parent) +
                           " cannot separate " + specs[slot].name +
                           " from its other parameters; it is held at " +
                           FormatSignificant(values.value(q, slot), 6);
          }
          keep.erase(keep.begin() + pick);
          again = true;
        }
        const int r = static_cast<int>(keep.size());
        if (r > 0) {
          Eigen::MatrixXd reduced(r, r);
          Eigen::VectorXd b(r);
          // Held slots stay at their values: N_kk x_k = rhs_k − N_kh v_h.
          std::vector<uint8_t> kept(m, 0);
          for (int a : keep) kept[a] = 1;
          for (int a = 0; a < r; ++a) {
            b(a) = rhs(keep[a]);
            for (int h = 0; h < m; ++h) {
              if (!kept[h]) {
                b(a) -=
                    normal(keep[a], h) * values.value(q, rows.slots[free[h]]);
              }
            }
            for (int e = 0; e < r; ++e)
              reduced(a, e) = normal(keep[a], keep[e]);
          }
          const Eigen::VectorXd x = reduced.ldlt().solve(b);
          for (int a = 0; a < r; ++a) {
            const int slot = rows.slots[free[keep[a]]];
            values.value(q, slot) = x(a);
            values.set_status(q, slot, ParameterStatus::kEstimated);
          }
        }
        // Held parameters the rows cannot see either way stay where they
        // are; what is left unidentified was never in a row.
      }
      frontier = std::move(next);
    }
    for (int32_t d : devices) {
      for (int s = 0; s < slots; ++s) {
        const ParameterStatus st = values.status(d, s);
        if (st == ParameterStatus::kFixed || st == ParameterStatus::kAnchored) {
          continue;
        }
        ++cg.unknowns;
        cg.rank += st == ParameterStatus::kEstimated;
        gauge_fixed += st == ParameterStatus::kGaugeFixed;
        cg.held += st == ParameterStatus::kHeld;
        cg.unidentified += st == ParameterStatus::kUnidentified;
      }
    }
    if (options.gauge == GaugePolicy::kSumToZero) {
      const auto shifted = [&](int32_t d, int s) {
        const ParameterStatus st = values.status(d, s);
        return st == ParameterStatus::kEstimated ||
               st == ParameterStatus::kGaugeFixed;
      };
      for (const GaugeDirection& g : model.declared_gauge()) {
        if (g.scale) continue;
        double deviation = 0, size = 0;
        for (int32_t d : devices) {
          for (int s = 0; s < slots; ++s) {
            if (g.coefficients[s] == 0 || !shifted(d, s)) continue;
            deviation += g.coefficients[s] * (values.value(d, s) - defaults[s]);
            size += g.coefficients[s] * g.coefficients[s];
          }
        }
        if (!(size > 0)) continue;
        for (int32_t d : devices) {
          for (int s = 0; s < slots; ++s) {
            if (g.coefficients[s] == 0 || !shifted(d, s)) continue;
            values.value(d, s) -= deviation / size * g.coefficients[s];
          }
        }
      }
      for (int32_t d : devices) {
        for (int s = 0; s < slots; ++s) {
          if (values.status(d, s) == ParameterStatus::kGaugeFixed) {
            values.set_status(d, s, ParameterStatus::kEstimated);
          }
        }
      }
      NormalizeKeepingHeld(model, obs, rows, devices, &values);
      cg.reference.clear();
      cg.pinned.clear();
    }
    result.gauge.push_back(std::move(cg));
  }
  result.stages.push_back(
      "reference: every " + kind +
      " against a neighbour already calibrated, "
      "on the events the two share, chained outwards from a reference " +
      kind + " (" + std::to_string(max_hops) + " hop(s) at most)");
  if (held_count > 0) {
    std::string names;
    for (size_t i = 0; i < held_names.size(); ++i) {
      names += (i ? ", " : "") + held_names[i];
    }
    if (held_count > static_cast<int64_t>(kNamesShown)) names += ", ...";
    result.notes.push_back(std::to_string(held_count) + " parameter(s) held (" +
                           names + "): for example, " + held_example);
  }
  result.uncertainty.skipped_because =
      "the chained reference method gives no standard errors (a " + kind +
      "'s parameters are conditional on its chain)";
  int64_t estimated = 0;
  for (int32_t d = 0; d < n; ++d) {
    for (int s = 0; s < slots; ++s) {
      estimated += values.status(d, s) == ParameterStatus::kEstimated;
    }
  }
  // Under sum-to-zero the gauge-set parameters became estimates too; they
  // are not unknowns the data determine.
  if (options.gauge == GaugePolicy::kSumToZero) estimated -= gauge_fixed;
  result.statistics.unknowns = estimated;
  result.statistics.gauge_constraints = gauge_fixed;
  return result;
}

}  // namespace macrocal
