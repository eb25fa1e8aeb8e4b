// Comparing methods on a file: what `macrocal compare` does, as one library
// call, for every model the registry knows — the paper's table for pair
// models (comparison.h: error against the truth, k-fold over directed
// pairs), and agreement of calibrated readings for event models
// (event_comparison.h: k-fold or blocked folds over events).
//
// The outputs share one set of keys for every model: per method `train` and
// `heldout` with avg_rel_error (null where a relative error means nothing),
// rmse, mean_abs_error, median_abs_error, p95_abs_error, max_abs_error,
// evaluated, total, coverage; `error` says what the error is.
#ifndef MACROCAL_COMPARE_REQUEST_H_
#define MACROCAL_COMPARE_REQUEST_H_

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "macrocal/calibration.h"
#include "macrocal/constraints.h"
#include "macrocal/metrics.h"
#include "macrocal/progress.h"
#include "macrocal/registry.h"
#include "macrocal/repeated_observations.h"
#include "macrocal/row_filter.h"

namespace macrocal {

struct CompareRequest {
  std::string model;  // empty: the registry's default model
  nlohmann::json model_options = nlohmann::json::object();
  std::string input;
  // Only the input rows where every condition holds (row_filter.h).
  std::vector<RowCondition> where;
  std::vector<Method> methods;  // empty: every method of the model
  // Pair models whose truth is a distance: one more row per file, joint
  // localisation with its known positions (comparison.h).
  std::vector<std::string> positions;
  CalibrationOptions calibration;  // method ignored
  // Holds and priors for every method's fits (constraints.h), e.g. a prior
  // on the gains of a localisation (--positions).
  ConstraintSources constraints;
  // Told of the reading; may be null (the folds' fits report nothing).
  ProgressSink* progress = nullptr;
  int folds = 5;         // 0: no held-out evaluation
  bool blocked = false;  // event models: contiguous blocks
  uint64_t seed = 1;
  Aggregation aggregate = Aggregation::kNone;  // pair models
};

struct MethodRow {
  Method method;
  std::string label;  // the method's name, or "anchors:K" (comparison.h)
  bool ok = true;
  std::string message;
  ErrorSummary train, heldout;
  bool has_truth = false;  // event models with a truth column
  ErrorSummary truth_train, truth_heldout;
  int failed_folds = 0;
};

struct CompareOutcome {
  std::string input;
  std::string model;
  nlohmann::json model_options;
  ObservationKind kind = ObservationKind::kPairs;
  int64_t observations = 0;  // rows compared (after aggregation)
  int64_t input_rows = 0;
  int32_t devices = 0;
  int32_t events = 0;  // event models
  std::string device_kind;
  Aggregation aggregate = Aggregation::kNone;
  int folds = 0;
  bool blocked = false;
  uint64_t seed = 1;
  Loss loss = Loss::kSquared;
  GaugePolicy gauge = GaugePolicy::kSumToZero;
  std::string unit;
  std::string error;  // what the error is
  std::vector<MethodRow> methods;
};

Result<CompareOutcome> Compare(const Registry& registry,
                               const CompareRequest& request);

std::string CompareText(const CompareOutcome& outcome);
nlohmann::ordered_json CompareJson(const CompareOutcome& outcome);

}  // namespace macrocal

#endif  // MACROCAL_COMPARE_REQUEST_H_
