#include "clock/clock_fit.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>
#include <queue>
#include <unordered_map>

#include "macrocal/number_format.h"
#include "macrocal/observation_graph.h"

namespace macrocal::clock {

const char* ToString(Strategy s) {
  switch (s) {
    case Strategy::kNone:
      return "none";
    case Strategy::kReference:
      return "reference";
    case Strategy::kJoint:
      return "joint";
  }
  return "?";
}

Result<Strategy> ParseStrategy(std::string_view name) {
  if (name == "joint") return Strategy::kJoint;
  if (name == "reference") return Strategy::kReference;
  if (name == "none") return Strategy::kNone;
  return InvalidArgument("unknown clock strategy '" + std::string(name) +
                         "' (none, reference, joint)");
}

namespace {

double WeightedRms(const ClockModel& model, const PairObservations& p,
                   const ParameterValues& v) {
  const std::vector<double> err = model.Calibrate(p, v);
  double s = 0, w = 0;
  for (int64_t i = 0; i < p.size(); ++i) {
    if (!std::isfinite(err[i])) continue;
    s += p.weight_of(i) * err[i] * err[i];
    w += p.weight_of(i);
  }
  return w > 0 ? std::sqrt(s / w) : 0.0;
}

// Classic RBS chained from a reference clock per component.
Result<ClockFit> FitReference(const ClockModel& model, const ClockPairs& cp,
                              const ClockFitOptions& options) {
  const PairObservations& p = cp.pairs;
  const int32_t n = p.devices.size();
  Result<std::vector<int64_t>> centres = model.CentresFor(p.devices);
  if (!centres.ok()) return centres.status();
  ClockFit fit;
  fit.strategy = Strategy::kReference;
  fit.gauge = options.gauge;
  fit.values = DefaultValues(model, n);
  fit.pair_rows = p.size();
  for (int32_t d = 0; d < n; ++d) {
    fit.values.set_status(d, ClockModel::kOffset,
                          ParameterStatus::kUnidentified);
    fit.values.set_status(d, ClockModel::kSkew,
                          model.clock_options().skew
                              ? ParameterStatus::kUnidentified
                              : ParameterStatus::kFixed);
  }
  // Rows per unordered pair of clocks.
  std::map<std::pair<int32_t, int32_t>, std::vector<int64_t>> edge_rows;
  std::vector<std::vector<int32_t>> neighbours(n);
  std::vector<int64_t> degree(n, 0);
  for (int64_t i = 0; i < p.size(); ++i) {
    const int32_t a = std::min(p.source[i], p.target[i]);
    const int32_t b = std::max(p.source[i], p.target[i]);
    auto& rows = edge_rows[{a, b}];
    if (rows.empty()) {
      neighbours[a].push_back(b);
      neighbours[b].push_back(a);
    }
    rows.push_back(i);
    ++degree[a];
    ++degree[b];
  }
  const auto shared = [&](int32_t a, int32_t b) {
    return edge_rows[{std::min(a, b), std::max(a, b)}].size();
  };
  const int32_t wanted =
      options.reference.empty() ? -1 : p.devices.Find(options.reference);
  if (!options.reference.empty() && wanted < 0) {
    return Status(StatusCode::kNotFound, "reference clock '" +
                                             options.reference +
                                             "' is not in the observations");
  }
  const std::vector<uint8_t> all(p.size(), 1);
  const ObservationGraph graph(p, all, {});
  const auto components = graph.Components();
  const bool with_skew = model.clock_options().skew;
  int64_t skew_held = 0;
  std::string skew_held_names;
  std::vector<int32_t> hops(n, -1);
  // Of a clock whose skew is held: the local time (τ) of the events it
  // shares with its chain parent, where its correction is determined.
  std::vector<double> held_at(n, 0.0);
  for (size_t c = 0; c < components.size(); ++c) {
    const auto& devices = components[c];
    if (devices.size() < 2) continue;
    int32_t ref = -1;
    for (int32_t d : devices) {
      if (d == wanted) ref = d;
    }
    if (ref < 0) {
      for (int32_t d : devices) {
        if (ref < 0 || degree[d] > degree[ref]) ref = d;
      }
    }
    fit.values.value(ref, ClockModel::kOffset) = 0;
    fit.values.set_status(ref, ClockModel::kOffset,
                          ParameterStatus::kGaugeFixed);
    if (with_skew) {
      fit.values.value(ref, ClockModel::kSkew) = 0;
      fit.values.set_status(ref, ClockModel::kSkew,
                            ParameterStatus::kGaugeFixed);
    }
    ComponentGauge cg;
    cg.component = static_cast<int32_t>(c);
    cg.num_devices = static_cast<int32_t>(devices.size());
    cg.reference = p.devices.name(ref);
    cg.directions.push_back("offset + c");
    cg.pinned.push_back("offset[" + cg.reference + "] = 0");
    if (with_skew) {
      cg.directions.push_back("global time x lambda");
      cg.pinned.push_back("skew[" + cg.reference + "] = 0");
    }
    // Breadth-first: fewest hops; a clock's parent is, among the clocks of
    // the previous hop, the one it shares most events with.
    hops[ref] = 0;
    std::vector<int32_t> frontier = {ref};
    int32_t max_hops = 0;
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
      std::sort(next.begin(), next.end());
      for (int32_t q : next) {
        int32_t parent = -1;
        for (int32_t f : neighbours[q]) {
          if (hops[f] == hops[q] - 1 &&
              (parent < 0 || shared(f, q) > shared(parent, q))) {
            parent = f;
          }
        }
        // Pairwise regression: y = global by the parent − t_q against τ_q.
        double sw = 0, sx = 0, sy = 0;
        std::vector<std::array<double, 3>> pts;
        for (int64_t i :
             edge_rows[{std::min(parent, q), std::max(parent, q)}]) {
          const bool q_is_target = p.target[i] == q;
          const double tau_q = q_is_target ? p.value[i] : p.reference[i];
          const double tau_p = q_is_target ? p.reference[i] : p.value[i];
          const double y =
              static_cast<double>((*centres)[parent] - (*centres)[q]) +
              (tau_p - tau_q) + fit.values.value(parent, ClockModel::kOffset) +
              ClockModel::kPpm * fit.values.value(parent, ClockModel::kSkew) *
                  tau_p;
          const double w = p.weight_of(i);
          pts.push_back({tau_q, y, w});
          sw += w;
          sx += w * tau_q;
          sy += w * y;
        }
        const double mx = sx / sw, my = sy / sw;
        double sxx = 0, sxy = 0;
        for (const auto& [x, y, w] : pts) {
          sxx += w * (x - mx) * (x - mx);
          sxy += w * (x - mx) * (y - my);
        }
        double slope = 0;
        if (with_skew) {
          if (sxx > 1e-18 * (1 + mx * mx) * sw) {
            slope = sxy / sxx;
            fit.values.set_status(q, ClockModel::kSkew,
                                  ParameterStatus::kEstimated);
          } else {
            if (++skew_held <= 5) {
              skew_held_names +=
                  (skew_held > 1 ? ", " : "") + p.devices.name(q);
            }
            fit.values.set_status(q, ClockModel::kSkew, ParameterStatus::kHeld);
            held_at[q] = mx;
          }
        }
        fit.values.value(q, ClockModel::kSkew) = slope / ClockModel::kPpm;
        fit.values.value(q, ClockModel::kOffset) = my - slope * mx;
        fit.values.set_status(q, ClockModel::kOffset,
                              ParameterStatus::kEstimated);
        fit.unknowns += with_skew ? 2 : 1;
      }
      max_hops = std::max(max_hops, next.empty() ? max_hops : hops[next[0]]);
      frontier = std::move(next);
    }
    fit.notes.push_back("component " + std::to_string(c) +
                        ": chained from reference clock " + cg.reference +
                        ", up to " + std::to_string(max_hops) + " hop(s)");
    if (options.gauge == GaugePolicy::kSumToZero) {
      for (int32_t d : devices) {
        for (int s : {ClockModel::kOffset, ClockModel::kSkew}) {
          if (fit.values.status(d, s) == ParameterStatus::kGaugeFixed) {
            fit.values.set_status(d, s, ParameterStatus::kEstimated);
          }
        }
      }
      if (with_skew) {
        model.NormalizeGauge(devices, &fit.values);
        // A held skew is reported at its held value (0: the clock runs at
        // the mean rate); its correction where its events are is kept.
        for (int32_t d : devices) {
          if (fit.values.status(d, ClockModel::kSkew) !=
              ParameterStatus::kHeld) {
            continue;
          }
          fit.values.value(d, ClockModel::kOffset) +=
              ClockModel::kPpm * fit.values.value(d, ClockModel::kSkew) *
              held_at[d];
          fit.values.value(d, ClockModel::kSkew) = 0.0;
        }
      } else {  // offsets only: mean offset 0
        double mean = 0;
        for (int32_t d : devices)
          mean += fit.values.value(d, ClockModel::kOffset);
        mean /= static_cast<double>(devices.size());
        for (int32_t d : devices)
          fit.values.value(d, ClockModel::kOffset) -= mean;
      }
      cg.reference.clear();
      cg.pinned.clear();
    }
    fit.components.push_back(std::move(cg));
  }
  if (skew_held > 0) {
    fit.notes.push_back(std::to_string(skew_held) +
                        " clock(s) share events at a single time with their "
                        "chain parent: skew held at 0 (" +
                        skew_held_names + (skew_held > 5 ? ", ..." : "") + ")");
  }
  fit.rms_residual = WeightedRms(model, p, fit.values);
  fit.backend = "pairwise regressions (closed form)";
  return fit;
}

}  // namespace

Result<ClockFit> FitClocks(const ClockModel& model, const ClockPairs& pairs,
                           const ClockFitOptions& options) {
  if (pairs.pairs.size() == 0) {
    return InvalidInput("no event is heard by two clocks: nothing to fit");
  }
  if (options.strategy == Strategy::kReference) {
    return FitReference(model, pairs, options);
  }
  if (options.strategy == Strategy::kNone) {
    ClockFit fit;
    fit.strategy = Strategy::kNone;
    fit.gauge = options.gauge;
    fit.values = DefaultValues(model, pairs.pairs.devices.size());
    fit.pair_rows = pairs.pairs.size();
    fit.rms_residual = WeightedRms(model, pairs.pairs, fit.values);
    fit.backend = "nothing solved";
    return fit;
  }
  CalibrationOptions copt;
  copt.method = Method::kJoint;
  copt.gauge = options.gauge;
  copt.reference = options.reference;
  copt.loss = options.loss;
  // The pair system's cofactor equals the event system's (event times
  // eliminated), but its row count does not: σ is scaled here by χ² over the
  // event system's degrees of freedom, receptions − events − unknowns.
  copt.uncertainty = UncertaintyMode::kOn;
  copt.weights_are_inverse_variances = true;
  Result<CalibrationResult> r = Calibrate(model, pairs.pairs, copt);
  if (!r.ok()) return r.status();
  ClockFit fit;
  {
    std::unordered_map<int32_t, int64_t> pairs_of_event;
    for (int32_t e : pairs.event) ++pairs_of_event[e];
    int64_t receptions = 0;
    for (const auto& [e, np] : pairs_of_event) {
      receptions += std::llround(
          (1.0 + std::sqrt(1.0 + 8.0 * static_cast<double>(np))) / 2.0);
    }
    const int64_t dof = receptions -
                        static_cast<int64_t>(pairs_of_event.size()) -
                        r->statistics.unknowns;
    const ParameterUncertainty& u = r->uncertainty;
    if (u.available && dof > 0) {
      const double s = std::sqrt(r->statistics.chi2 / static_cast<double>(dof));
      const int32_t n = pairs.pairs.devices.size();
      fit.sigma.assign(static_cast<size_t>(n) * 2,
                       std::numeric_limits<double>::quiet_NaN());
      for (int32_t d = 0; d < n; ++d) {
        for (int slot : {ClockModel::kOffset, ClockModel::kSkew}) {
          fit.sigma[static_cast<size_t>(d) * 2 + slot] = s * u.Sigma(d, slot);
        }
      }
      fit.sigma_note = "value ± one standard error, noise level " +
                       FormatSignificant(s, 4) + " " + model.calibrated_unit() +
                       " from chi2 on " + std::to_string(dof) +
                       " degrees of freedom (" + std::to_string(receptions) +
                       " receptions, " + std::to_string(pairs_of_event.size()) +
                       " events)";
    } else {
      fit.sigma_note =
          u.available ? "no degrees of freedom left" : u.skipped_because;
    }
  }
  fit.strategy = Strategy::kJoint;
  fit.gauge = options.gauge;
  fit.values = std::move(r->values);
  fit.components = std::move(r->gauge);
  fit.notes = std::move(r->notes);
  fit.notes.erase(
      std::remove_if(fit.notes.begin(), fit.notes.end(),
                     [](const std::string& s) {
                       return s.find("is not used: the sum-to-zero") !=
                              std::string::npos;
                     }),
      fit.notes.end());
  fit.pair_rows = pairs.pairs.size();
  fit.unknowns = r->statistics.unknowns;
  fit.rms_residual = WeightedRms(model, pairs.pairs, fit.values);
  fit.backend = r->statistics.backend;
  return fit;
}

}  // namespace macrocal::clock
