// Fitting a model to a file: what `macrocal fit` does, as one library call,
// for every model the registry knows (pairs or events). The command-line
// program turns its flags into a FitRequest and FitOutcome into output; the
// Python package does the same.
//
// Steps: create the model from the registry with the options; read the
// observations ("-": standard input) with the model's columns; for event
// models complete the options from the data (a clock's centres) and
// re-create the model with them; aggregate repeated pair observations if
// asked; add the holds, priors and anchors; fit (Calibrate or
// CalibrateEvents).
//
// Joint localisation (FitRequest::positions): the truth is replaced by the
// distances between known and estimated positions (CalibrateWithPositions).
//
// Fault exclusion (FitRequest::exclude_faults, faults.h): after reading,
// DetectFaults runs on the observations with the same model, calibration
// options and constraints (it takes no priors, and rows are not aggregated
// first); the fit then leaves out the readings it excluded in the end, as
// a fit of the file without those rows would (event models take their
// options from the readings kept), and the outcome carries the report.
#ifndef MACROCAL_FIT_REQUEST_H_
#define MACROCAL_FIT_REQUEST_H_

#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "macrocal/calibration.h"
#include "macrocal/constraints.h"
#include "macrocal/dataset.h"
#include "macrocal/fault_options.h"
#include "macrocal/model_instance.h"
#include "macrocal/positions.h"
#include "macrocal/progress.h"
#include "macrocal/registry.h"
#include "macrocal/repeated_observations.h"
#include "macrocal/row_filter.h"

namespace macrocal {

struct FaultReport;  // faults.h (which needs FitRequest)

struct FitRequest {
  std::string model;  // empty: the registry's default model
  nlohmann::json model_options = nlohmann::json::object();
  std::string input;
  // Only the input rows where every condition holds (row_filter.h).
  std::vector<RowCondition> where;
  // Method (empty method list: the model's default), gauge, reference,
  // loss, uncertainty, ...; the holds and priors of `constraints` are added.
  CalibrationOptions calibration;
  bool method_given = false;  // false: the model's default method
  ConstraintSources constraints;
  Aggregation aggregate = Aggregation::kNone;  // pair models only
  // Set: detect faults first and fit without the readings excluded.
  std::optional<FaultOptions> exclude_faults;
  // Non-empty: joint localisation and calibration (localisation.h) with the
  // known positions of this file; pair models whose truth is a distance,
  // joint method only; the rows' truth is not needed and not used.
  std::string positions;
  // Keep every input row's text, for FitResidualsCsv.
  bool keep_input_rows = false;
  // Told of each stage (reading, assembling, solving...); may be null.
  ProgressSink* progress = nullptr;
};

// What an event fit counts that the pair machinery does not.
struct EventCounts {
  int64_t readings_used = 0;
  int32_t events = 0;
  int32_t events_used = 0;
  int32_t single_reading_events = 0;
  int64_t pair_rows = 0;
};

// Wall time of the steps of Fit (differs run to run: not in any file that
// must be byte-identical). The solver's own split is in
// result.statistics (analyse, factor, solve).
struct FitTimings {
  double read_seconds = 0;  // parse the file into observations
  double fit_seconds = 0;   // Calibrate / CalibrateEvents (assemble, solve)
};

struct FitOutcome {
  ModelInstance model;     // as fitted (event models: options from the data)
  Dataset data;            // pairs aggregated when asked; without the excluded
  int64_t input_rows = 0;  // observations read
  bool aggregated = false;
  CalibrationResult result;
  EventCounts events;  // event models
  FitTimings timings;
  // Per observation (pairs: per row of data.pairs; events: per reading):
  // residual in the model's residual unit (NaN where not used).
  std::vector<double> residual;
  // With FitRequest::positions: every device's position.
  std::optional<PositionEstimates> positions;
  // With exclude_faults: the fault report (its indices are those of the
  // observations read; FaultReport::excluded marks the ones left out).
  std::shared_ptr<const FaultReport> faults;
};

Result<FitOutcome> Fit(const Registry& registry, const FitRequest& request);

}  // namespace macrocal

#endif  // MACROCAL_FIT_REQUEST_H_
