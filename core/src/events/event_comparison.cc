#include "macrocal/event_comparison.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>
#include <random>

#include "events/event_values.h"
#include "macrocal/event_fit.h"

namespace macrocal {
namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

// Pairwise differences of calibrated readings within the events of
// `in_set`, appended to `errors` (NaN where one of the two is not usable).
void PairErrors(const EventObservations& obs, const std::vector<double>& within,
                const std::vector<uint8_t>& in_set,
                std::vector<double>* errors) {
  for (const std::vector<int64_t>& event : obs.ByEvent()) {
    if (event.empty() || !in_set[obs.event[event.front()]]) continue;
    for (size_t a = 0; a < event.size(); ++a) {
      for (size_t b = a + 1; b < event.size(); ++b) {
        errors->push_back(within[event[b]] - within[event[a]]);
      }
    }
  }
}

// The connected component of every device: devices are joined by the
// events they share (each component has its own gauge, so its own map onto
// the truth).
std::vector<int32_t> DeviceComponents(const EventObservations& obs) {
  std::vector<int32_t> parent(obs.devices.size());
  std::iota(parent.begin(), parent.end(), 0);
  const auto find = [&](int32_t d) {
    while (parent[d] != d) d = parent[d] = parent[parent[d]];
    return d;
  };
  std::vector<int32_t> first(obs.num_events(), -1);
  for (int64_t i = 0; i < obs.size(); ++i) {
    int32_t& f = first[obs.event[i]];
    if (f < 0) {
      f = obs.device[i];
    } else {
      parent[find(obs.device[i])] = find(f);
    }
  }
  for (int32_t d = 0; d < obs.devices.size(); ++d) parent[d] = find(d);
  return parent;
}

// Errors against truth after fitting the gauge map (offset, and scale when
// the model has a scale gauge) over the usable readings of `in_set`, one
// map per connected component.
void TruthErrors(const EventModel& model, const EventObservations& obs,
                 const std::vector<double>& minus_truth,
                 const std::vector<uint8_t>& in_set,
                 std::vector<double>* errors) {
  bool scale = false;
  for (const GaugeDirection& g : model.declared_gauge()) scale |= g.scale;
  const std::vector<int32_t> component = DeviceComponents(obs);
  std::map<int32_t, std::vector<int64_t>> used;
  for (int64_t i = 0; i < obs.size(); ++i) {
    if (!in_set[obs.event[i]]) continue;
    if (std::isnan(minus_truth[i])) {
      errors->push_back(kNan);
      continue;
    }
    used[component[obs.device[i]]].push_back(i);
  }
  for (const auto& [c, readings] : used) {
    // e_i = d_i + α + γ x_i with d_i = calibrated − truth and x_i the
    // calibrated value relative to the component's first truth (exact
    // differences).
    const int64_t reference = readings.front();
    const int p = scale ? 2 : 1;
    Eigen::MatrixXd a(readings.size(), p);
    Eigen::VectorXd d(readings.size());
    for (size_t r = 0; r < readings.size(); ++r) {
      const int64_t i = readings[r];
      d(r) = minus_truth[i];
      a(r, 0) = 1;
      if (scale) {
        a(r, 1) = minus_truth[i] + obs.truth[i].Minus(obs.truth[reference]);
      }
    }
    const Eigen::VectorXd x = a.colPivHouseholderQr().solve(-d);
    const Eigen::VectorXd e = d + a * x;
    for (size_t r = 0; r < readings.size(); ++r) errors->push_back(e(r));
  }
}

struct Evaluation {
  ErrorSummary pairs, truth;
};

Result<Evaluation> Evaluate(const EventModel& model,
                            const EventObservations& obs,
                            const ParameterValues& values,
                            const std::vector<uint8_t>& in_set) {
  Evaluation out;
  Result<std::vector<double>> within =
      CalibratedWithinEvents(model, obs, values);
  if (!within.ok()) return within.status();
  std::vector<double> errors;
  PairErrors(obs, *within, in_set, &errors);
  out.pairs = SummarizeAbsoluteErrors(errors);
  if (obs.has_truth()) {
    Result<std::vector<double>> minus =
        CalibratedMinusTruth(model, obs, values);
    if (!minus.ok()) return minus.status();
    std::vector<double> truth_errors;
    TruthErrors(model, obs, *minus, in_set, &truth_errors);
    out.truth = SummarizeAbsoluteErrors(truth_errors);
  }
  return out;
}

// Pooled held-out errors: kept as lists and summarised once.
struct Pool {
  std::vector<double> pairs, truth;
};

}  // namespace

std::vector<int> AssignEventFolds(const EventObservations& obs, int folds,
                                  uint64_t seed, bool blocked) {
  const int32_t n = obs.num_events();
  std::vector<int> fold(n, 0);
  if (folds < 2 || n == 0) return fold;
  std::vector<int32_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  if (blocked) {
    if (!obs.order.empty()) {
      std::vector<double> sum(n, 0), count(n, 0);
      for (int64_t i = 0; i < obs.size(); ++i) {
        sum[obs.event[i]] += obs.order[i];
        count[obs.event[i]] += 1;
      }
      std::stable_sort(order.begin(), order.end(), [&](int32_t a, int32_t b) {
        return sum[a] / std::max(1.0, count[a]) <
               sum[b] / std::max(1.0, count[b]);
      });
    }
    for (int32_t k = 0; k < n; ++k) {
      fold[order[k]] = static_cast<int>(static_cast<int64_t>(k) * folds / n);
    }
    return fold;
  }
  std::mt19937_64 rng(seed);
  std::shuffle(order.begin(), order.end(), rng);
  for (int32_t k = 0; k < n; ++k) fold[order[k]] = k % folds;
  return fold;
}

Result<std::vector<EventMethodComparison>> CompareEventMethods(
    const EventModel& model, const EventObservations& obs,
    const EventComparisonOptions& options) {
  const std::vector<int> fold =
      AssignEventFolds(obs, options.folds, options.seed, options.blocked);
  const std::vector<uint8_t> all(obs.num_events(), 1);
  std::vector<EventMethodComparison> out;
  for (Method method : options.methods) {
    EventMethodComparison row;
    row.method = method;
    CalibrationOptions copt = options.calibration;
    copt.method = method;
    copt.uncertainty = UncertaintyMode::kOff;
    // The folds eliminate in the order the whole fit found (the devices,
    // and so the keys of the order, are the same in every fold).
    EliminationOrders orders;
    copt.elimination_orders = &orders;
    Result<EventFitResult> fit = CalibrateEvents(model, obs, copt);
    if (!fit.ok()) {
      if (fit.status().code() == StatusCode::kInvalidArgument) {
        return fit.status();
      }
      row.ok = false;
      row.message = fit.status().message();
      out.push_back(std::move(row));
      continue;
    }
    Result<Evaluation> train =
        Evaluate(model, obs, fit->calibration.values, all);
    if (!train.ok()) return train.status();
    row.train = train->pairs;
    row.truth_train = train->truth;
    if (options.folds >= 2) {
      Pool pool;
      for (int f = 0; f < options.folds; ++f) {
        std::vector<uint8_t> fitted(obs.num_events()), held(obs.num_events());
        for (int32_t e = 0; e < obs.num_events(); ++e) {
          fitted[e] = fold[e] != f;
          held[e] = fold[e] == f;
        }
        const EventObservations training = obs.SubsetOfEvents(fitted);
        Result<EventFitResult> part = CalibrateEvents(model, training, copt);
        ParameterValues values;
        if (part.ok()) {
          values = part->calibration.values;
        } else {
          ++row.failed_folds;
          // Nothing calibrated: every held-out pair counts, none evaluated.
          values = ParameterValues(obs.devices.size(),
                                   std::vector<double>(model.num_parameters()));
          for (int32_t d = 0; d < obs.devices.size(); ++d) {
            for (int s = 0; s < model.num_parameters(); ++s) {
              values.set_status(d, s, ParameterStatus::kUnidentified);
            }
          }
        }
        Result<std::vector<double>> within =
            CalibratedWithinEvents(model, obs, values);
        if (!within.ok()) return within.status();
        PairErrors(obs, *within, held, &pool.pairs);
        if (obs.has_truth()) {
          Result<std::vector<double>> minus =
              CalibratedMinusTruth(model, obs, values);
          if (!minus.ok()) return minus.status();
          TruthErrors(model, obs, *minus, held, &pool.truth);
        }
      }
      row.heldout = SummarizeAbsoluteErrors(pool.pairs);
      if (obs.has_truth())
        row.truth_heldout = SummarizeAbsoluteErrors(pool.truth);
    }
    out.push_back(std::move(row));
  }
  return out;
}

}  // namespace macrocal
