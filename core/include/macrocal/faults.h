// Residual-based fault detection after a joint fit (RAIM-style detection,
// identification and exclusion), for pair and event models alike.
//
// The fit is weighted least squares; its residuals r_i (model units) and
// weights w_i give:
// - the global test: T = Σ w_i r_i² / σ² against χ² with the fit's degrees
//   of freedom, where σ is the noise scale: 1 when the weights are inverse
//   variances (a priori), otherwise estimated robustly, 1.4826 × the median
//   |u_i| of the unscaled standardised residuals u_i below (a scale the
//   faults themselves do not inflate);
// - per reading the w-test (Baarda): w_i = r_i √w_i / (σ √(1 − h_ii)), with
//   h_ii the leverage of the reading in the least-squares fit (for events:
//   with every event's stimulus an unknown) and 1 − h_ii its redundancy
//   number; w_i ~ N(0, 1) without a fault. A reading whose redundancy is
//   below FaultOptions::min_redundancy cannot be tested (a fault there
//   moves the fit, not the residual) and is listed as untestable;
// - per device and role the sum of w_i² over its testable readings against
//   χ² with that many degrees of freedom, and the kind of fault its
//   residuals suggest (below).
//
// One false-alarm rate α sets every threshold: the global test at α; the
// readings' w-tests at the Šidák level 1 − (1 − α)^(1/n) over the n
// testable readings, and the devices' tests likewise over the devices and
// roles tested, so that α is the family-wise rate of each family.
//
// Events (event models, an event with three readings or more): the event's
// share of the weighted sum of squares against χ² with the event's
// redundancy as degrees of freedom, at the Šidák level over the events
// tested (core/src/faults/event_tests.h gives the reasoning). An event
// whose stimulus is wrong makes every reading of it disagree; it is a
// candidate for exclusion as a whole when its test rejects and still
// rejects once its worst reading is taken out (one faulty reading does not
// explain it).
//
// Identification and exclusion: while the global test fails, the worst
// reading (largest |w| whose test rejects) or a candidate event is
// excluded, and the fit is repeated and tested again. The event goes when
// it holds the worst reading, when no reading's test rejects, or when its
// Šidák-adjusted p-value (over the events tested) is not above the worst
// reading's (over the readings tested); readings excluded with their event
// do not count against their devices.
// It stops when the global test passes, when nothing rejects, when the fit
// would no longer be identifiable, or after `max_rounds`. Against swamping
// (a good reading excluded because a fault next to it inflated its
// residual), each excluded reading is then tried back in the final fit and
// kept if its w-test there does not reject. Masking (faults that hide each
// other) is met by excluding one at a time and refitting.
//
// Devices. A device role is flagged when its test rejects on the final fit,
// or when at least `min_readings_for_device` of its readings were excluded.
// Kinds: from its w on the final fit and the raw value of each reading,
// "bias" (the mean of w dominates its spread), "gain" (w follows the raw
// value), "noise" (spread without a mean), "outliers" (a fifth of the
// readings carry the excess, of one sign), "stuck" (event models: the
// device's readings do not vary while the events it saw do); from its
// excluded readings against the final fit, "outliers" when they all have one
// sign (NLOS-like) and "noise" otherwise. A bias or gain error the model's
// own parameters absorb is no fault and is not seen. Steps and drift (with
// an order column) are not yet told apart from bias and noise.
#ifndef MACROCAL_FAULTS_H_
#define MACROCAL_FAULTS_H_

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "macrocal/dataset.h"
#include "macrocal/fault_options.h"
#include "macrocal/fit_request.h"
#include "macrocal/model_instance.h"
#include "macrocal/registry.h"
#include "macrocal/status.h"

namespace macrocal {

struct GlobalTest {
  double chi2 = 0;  // Σ w r² / σ²
  int64_t dof = 0;
  double p_value = 1;
  double sigma = 1;          // noise scale used, in the model's unit × √w
  std::string sigma_source;  // "a priori (weights are inverse variances)"
  bool passed = true;        // p_value ≥ α
};

struct ReadingTest {
  int64_t observation = -1;  // index into the dataset's observations
  int64_t line = 0;          // line of the input file (first data row: 2)
  std::vector<std::string> devices;  // source, target; or the device
  // Model units: for an excluded reading, against the final fit (which it
  // no longer pulls); its w, redundancy and p-value are those of the round
  // that excluded it.
  double residual = 0;
  double standardised_residual = 0;  // w
  double redundancy = 0;             // 1 − leverage
  double p_value = 1;                // two-sided, per test
  bool testable = true;
};

struct DeviceTest {
  std::string id;
  std::string role;      // "transmitter", "receiver", "clock", "sensor", ...
  std::string kind;      // see the header comment
  double statistic = 0;  // Σ w² over its testable readings
  int64_t readings = 0;  // testable readings (the test's dof)
  double p_value = 1;
  double effect = 0;  // mean residual (bias, outliers) or residual RMS
                      // (noise), in the model's unit; gain: the slope of
                      // the residual against the raw value
  std::string effect_unit;
};

struct FaultRound {
  GlobalTest global;
  // What this round excluded: a reading (line) or a device role; empty in
  // the last round.
  std::string excluded;
  // The same as data: the input lines excluded, and the device (stuck) or
  // the event they belong to (two readings, or excluded by its event
  // test), when the round excluded one.
  std::vector<int64_t> lines;
  std::string device, event;
  // |w| of the reading; an event's test statistic (three readings or more);
  // NaN for a stuck device.
  double statistic = 0;
  double p_value = 1;
  double dof = 0;  // of an event's test; 0 for a reading or a device
};

// An event excluded as a whole by its event test (three readings or more),
// as it showed in the round that excluded it.
struct EventTest {
  std::string event;                 // its id
  std::vector<int64_t> lines;        // its readings' input lines
  std::vector<std::string> devices;  // of those readings
  double statistic = 0;              // Σ w r² / σ² over its readings
  double dof = 0;                    // its redundancy, Σ (1 − h)
  double p_value = 1;
  // The same once its worst reading is taken out (dof − 1): still
  // rejecting, so one faulty reading does not explain the event.
  double remainder = 0;
  double remainder_p_value = 1;
};

struct FaultReport {
  std::string model;
  // The parameter file the readings were tested against
  // (TestAgainstCalibration); empty when the calibration was fitted here.
  std::string calibration;
  std::string unit;  // of residuals and effects
  double alpha = 0;
  double reading_threshold = 0;  // |w| above which a reading is flagged
  int64_t observations = 0;
  GlobalTest initial, final_test;
  std::vector<FaultRound> rounds;
  std::vector<DeviceTest> flagged_devices;
  // Events excluded whole by their event test, in the order excluded (their
  // readings are also in flagged_observations).
  std::vector<EventTest> flagged_events;
  // Excluded and still rejected readings, in input order.
  std::vector<ReadingTest> flagged_observations;
  std::vector<ReadingTest> untestable;
  int64_t restored = 0;  // excluded readings tried back in and kept
  std::vector<std::string> notes;
  // Per observation of the dataset, from the final fit: excluded in the
  // end; the residual (model units), standardised residual w and redundancy
  // 1 − h (NaN where excluded, unused or untestable).
  std::vector<uint8_t> excluded;
  std::vector<double> residual, standardised_residual, redundancy;
  // Per observation: its line in the input (first data row: 2).
  std::vector<int64_t> lines;
};

// Fits `request` (joint method, least squares; the gauge does not matter
// to any test) and runs detection, identification and exclusion.
Result<FaultReport> DetectFaults(const Registry& registry,
                                 const FitRequest& request,
                                 const FaultOptions& options);

// The same on observations already read: `model` as created for `data`
// (event models: with the options from the data, as Fit makes it); the
// request's calibration options and constraints are used, its input and
// aggregation are not. Fit uses it for FitRequest::exclude_faults.
Result<FaultReport> DetectFaults(const ModelInstance& model,
                                 const Dataset& data, const FitRequest& request,
                                 const FaultOptions& options);

// What a fit after exclusion (FitRequest::exclude_faults) records of it: the
// parameter file's "excluded" object, with alpha, final (the global test
// after exclusion: chi2, dof, p_value, sigma, sigma_source, passed),
// readings (each excluded reading: line, devices, standardised_residual,
// p_value, as in the round that excluded it), flagged_devices (id, role,
// kind) and notes.
nlohmann::json ExcludedFaultsJson(const FaultReport& report);
// One sentence of it for the fit's summary: how many readings were
// excluded, at which lines, and what the global test says after.
std::string ExcludedFaultsSummary(const FaultReport& report);

// Testing new readings against a calibration fitted before (`macrocal
// faults --params FILE`): the model and its parameters come from the
// parameter file that `fit` wrote, and nothing is refitted. Each reading's
// residual is against that calibration; its redundancy is 1 for pair models
// (the reading took no part in the fit) and 1 − w_i / W_e for event models
// (the event's stimulus is still the weighted mean of its calibrated
// readings, W_e their weights' sum: a reading alone in its event cannot be
// tested). The calibration's own uncertainty is left out: exact when it was
// fitted on many more readings than it has parameters (a note gives the
// mean variance factor 1 + unknowns / observations of its fit above 1.02).
// Degrees of freedom: the readings tested (pairs), readings − events (events).
// The global test, the w-tests and the device tests are those of DetectFaults,
// with the same Šidák thresholds; there are no exclusion rounds (nothing is
// refitted), and a device whose calibration has moved since (a bias the fit
// would absorb) is seen here. σ, by `sigma`:
// - kCalibration: the fit's noise scale stored in the file (fit/noise_scale,
//   fit_report.h FitNoiseScale); for files without it (older versions),
//   √(fit/reduced_chi2), which faults in the calibration data inflate;
// - kWeights: 1, the weights being inverse variances;
// - kData: estimated robustly from the readings tested, as DetectFaults
//   does (inflated when most of them are faulty).
// Errors: a file of another model than `model` (when given), model options
// that disagree with the file's, devices of the readings that the file does
// not calibrate. Readings that need a parameter the file leaves unidentified
// are listed as untestable.
enum class NoiseScaleSource { kCalibration, kWeights, kData };

struct CalibrationTestRequest {
  std::string params;  // parameter file from `fit` ("-": standard input)
  std::string input;   // readings to test ("-": standard input)
  // Only the input rows where every condition holds (row_filter.h).
  std::vector<RowCondition> where;
  std::string model;  // empty: the file's model; else it must be the file's
  // Options given: each must agree with the file's (the file's rule).
  nlohmann::json model_options = nlohmann::json::object();
  NoiseScaleSource sigma = NoiseScaleSource::kCalibration;
};

Result<FaultReport> TestAgainstCalibration(
    const Registry& registry, const CalibrationTestRequest& request,
    const FaultOptions& options);

// The report for people, and as JSON with the keys global (chi2, dof,
// p_value, sigma, sigma_source, passed), rounds, flagged_devices (id, role,
// kind, statistic, readings, p_value, effect, unit) and
// flagged_observations (line, devices, residual, standardised_residual,
// redundancy, p_value), flagged_events (event, lines, devices, statistic,
// dof, p_value, remainder, remainder_p_value), untestable, notes; and
// calibration, the parameter file tested against, when there is one.
std::string FaultReportText(const FaultReport& report);
std::string FaultReportJson(const FaultReport& report);

}  // namespace macrocal

#endif  // MACROCAL_FAULTS_H_
