#include "macrocal/comparison.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <numeric>
#include <random>
#include <utility>

#include "macrocal/localisation.h"

namespace macrocal {

std::vector<int> AssignFolds(const PairObservations& obs, int folds,
                             uint64_t seed) {
  if (folds < 1) return std::vector<int>(obs.size(), 0);
  std::vector<std::pair<int32_t, int32_t>> pairs(obs.size());
  for (int64_t i = 0; i < obs.size(); ++i)
    pairs[i] = {obs.source[i], obs.target[i]};
  std::vector<std::pair<int32_t, int32_t>> unique = pairs;
  std::sort(unique.begin(), unique.end());
  unique.erase(std::unique(unique.begin(), unique.end()), unique.end());
  std::vector<int> order(unique.size());
  std::iota(order.begin(), order.end(), 0);
  std::mt19937_64 rng(seed);
  std::shuffle(order.begin(), order.end(), rng);
  std::vector<int> fold_of_pair(unique.size());
  for (size_t k = 0; k < order.size(); ++k) {
    fold_of_pair[order[k]] = static_cast<int>(k % static_cast<size_t>(folds));
  }
  std::vector<int> fold(obs.size());
  for (int64_t i = 0; i < obs.size(); ++i) {
    const auto it = std::lower_bound(unique.begin(), unique.end(), pairs[i]);
    fold[i] = fold_of_pair[it - unique.begin()];
  }
  return fold;
}

Result<std::vector<MethodComparison>> CompareMethods(
    const Model& model, const PairObservations& obs,
    const ComparisonOptions& options) {
  if (!obs.has_reference()) {
    return InvalidArgument("compare needs known answers: column '" +
                           model.columns().reference + "' is missing");
  }
  std::vector<int> fold;
  if (options.folds >= 2) fold = AssignFolds(obs, options.folds, options.seed);
  std::vector<MethodComparison> out;
  // One row: `fit` on all observations, then on every fold's training rows.
  using FitFunction =
      std::function<Result<CalibrationResult>(const PairObservations&)>;
  const auto compare = [&](Method method, std::string label,
                           const FitFunction& fit_rows) {
    MethodComparison row;
    row.method = method;
    row.label = std::move(label);
    Result<CalibrationResult> full = fit_rows(obs);
    if (!full.ok()) {
      row.ok = false;
      row.message = full.status().message();
      out.push_back(std::move(row));
      return;
    }
    row.train =
        SummarizeErrors(model.Calibrate(obs, full->values), obs.reference);
    if (!fold.empty()) {
      std::vector<double> predicted(obs.size(),
                                    std::numeric_limits<double>::quiet_NaN());
      for (int k = 0; k < options.folds; ++k) {
        std::vector<uint8_t> train(obs.size()), test(obs.size());
        for (int64_t i = 0; i < obs.size(); ++i) {
          train[i] = fold[i] != k;
          test[i] = fold[i] == k;
        }
        Result<CalibrationResult> fit = fit_rows(obs.Subset(train));
        if (!fit.ok()) {
          ++row.failed_folds;
          continue;
        }
        const PairObservations test_obs = obs.Subset(test);
        const std::vector<double> p = model.Calibrate(test_obs, fit->values);
        int64_t j = 0;
        for (int64_t i = 0; i < obs.size(); ++i) {
          if (test[i]) predicted[i] = p[j++];
        }
      }
      row.heldout = SummarizeErrors(predicted, obs.reference);
    }
    out.push_back(std::move(row));
  };
  for (Method method : options.methods) {
    CalibrationOptions copt = options.calibration;
    copt.method = method;
    copt.uncertainty = UncertaintyMode::kOff;  // compare reports errors only
    // The folds eliminate the parameters in the order found for the whole
    // network: one ordering instead of one per fold.
    auto orders = std::make_shared<EliminationOrders>();
    copt.elimination_orders = orders.get();
    // The auto-calibration is scored as it runs in the field: without the
    // known distances, which only judge its result.
    compare(method, ToString(method),
            [&model, copt, orders, method](const PairObservations& o) {
              if (method != Method::kAuto) return Calibrate(model, o, copt);
              PairObservations copy = o;
              copy.reference.clear();
              return Calibrate(model, copy, copt);
            });
  }
  std::map<int64_t, int> per_count;
  for (const KnownPositions& k : options.positions) ++per_count[k.size()];
  for (const KnownPositions& known : options.positions) {
    CalibrationOptions copt = options.calibration;
    copt.method = Method::kJoint;
    copt.uncertainty = UncertaintyMode::kOff;
    const std::string label = per_count[known.size()] > 1
                                  ? known.name
                                  : "anchors:" + std::to_string(known.size());
    compare(Method::kJoint, label,
            [&model, copt,
             &known](const PairObservations& o) -> Result<CalibrationResult> {
              Result<LocalisationResult> r =
                  CalibrateWithPositions(model, o, known, copt);
              if (!r.ok()) return r.status();
              return std::move(r->calibration);
            });
  }
  return out;
}

}  // namespace macrocal
