// Testing new readings against a calibration fitted before (faults.h,
// TestAgainstCalibration): residuals at the parameter file's values, no
// refit, the tests of DetectFaults.
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "faults/fault_rounds.h"
#include "faults/fault_statistics.h"
#include "macrocal/dataset.h"
#include "macrocal/faults.h"
#include "macrocal/input_file.h"
#include "macrocal/model_instance.h"
#include "macrocal/number_format.h"
#include "macrocal/parameter_file.h"

namespace macrocal {

using faults_internal::DeviceRole;
using faults_internal::RoundResiduals;
using faults_internal::RoundTests;

namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

// The first ten of `items`, comma-separated.
std::string FirstOf(const std::vector<std::string>& items) {
  std::string list;
  for (size_t i = 0; i < items.size() && i < 10; ++i) {
    list += (i ? ", " : "") + items[i];
  }
  if (items.size() > 10) {
    list += ", ... (" + std::to_string(items.size()) + " in all)";
  }
  return list;
}

// The model options given must say what the file says.
Status CheckGivenOptions(const nlohmann::json& given,
                         const nlohmann::json& in_file,
                         const std::string& params) {
  if (!given.is_object()) return Status::Ok();
  for (const auto& [key, value] : given.items()) {
    if (!in_file.is_object() || !in_file.contains(key)) {
      return InvalidArgument(params +
                             ": the calibration has no model option '" + key +
                             "': the model and its options come from "
                             "the parameter file (leave the option out)");
    }
    if (in_file[key] != value) {
      return InvalidArgument(params + ": the calibration was fitted with " +
                             key + " = " + in_file[key].dump() + ", not " +
                             value.dump() +
                             " (leave the option out, or test against a "
                             "calibration fitted with it)");
    }
  }
  return Status::Ok();
}

// Residuals, weights and leverages of every reading at the file's values.
Result<RoundResiduals> ResidualsAt(const ModelInstance& model,
                                   const Dataset& data,
                                   const ParameterValues& values) {
  const int64_t n = data.size();
  RoundResiduals round;
  round.weight.assign(n, kNan);
  round.leverage.assign(n, kNan);
  if (model.kind() == ObservationKind::kPairs) {
    // A clear message when the readings lack what the model needs.
    DesignRows rows;
    if (Status s = model.pair->Linearize(data.pairs, values, &rows); !s.ok()) {
      return s;
    }
    round.residual = faults_internal::PredictedPairResiduals(
        *model.pair, data.pairs, values);
    for (int64_t i = 0; i < n; ++i) {
      if (!std::isfinite(round.residual[i])) continue;
      round.weight[i] = data.pairs.weight_of(i);
      round.leverage[i] = 0;  // the reading took no part in the fit
      ++round.dof;
    }
  } else {
    const std::vector<uint8_t> keep(n, 1);
    round.residual = faults_internal::PredictedReadingResiduals(
        *model.event, data.events, keep, values);
    // Each event's stimulus is the weighted mean of its calibrated
    // readings: leverage w_i / W_e, and one degree of freedom per event.
    for (const std::vector<int64_t>& event : data.events.ByEvent()) {
      double total = 0;
      int64_t used = 0;
      for (int64_t i : event) {
        if (!std::isfinite(round.residual[i])) continue;
        total += data.events.weight_of(i);
        ++used;
      }
      if (used == 0) continue;
      round.dof += used - 1;
      for (int64_t i : event) {
        if (!std::isfinite(round.residual[i])) continue;
        round.weight[i] = data.events.weight_of(i);
        round.leverage[i] = round.weight[i] / total;
      }
    }
  }
  round.predicted = round.residual;
  return round;
}

}  // namespace

Result<FaultReport> TestAgainstCalibration(
    const Registry& registry, const CalibrationTestRequest& request,
    const FaultOptions& options) {
  if (!(options.alpha > 0 && options.alpha < 1)) {
    return InvalidArgument(
        "the false-alarm rate alpha must be in (0, 1), got " +
        FormatShortest(options.alpha));
  }
  if (request.params == "-" && request.input == "-") {
    return InvalidArgument(
        "the parameter file and the readings cannot both be standard input "
        "('-')");
  }
  Result<ParameterFile> file = ReadParameterFile(request.params);
  if (!file.ok()) return file.status();
  const std::string params = InputName(request.params);
  if (!request.model.empty() && request.model != file->model) {
    return InvalidArgument(params + " is a calibration of model '" +
                           file->model + "', not '" + request.model +
                           "': readings are tested against a calibration of "
                           "their own model (leave --model out to take the "
                           "file's)");
  }
  if (Status s =
          CheckGivenOptions(request.model_options, file->model_options, params);
      !s.ok()) {
    return s;
  }
  Result<ModelInstance> model =
      CreateModel(registry, file->model, file->model_options);
  if (!model.ok()) {
    return Status(model.status().code(),
                  params + ": " + model.status().message());
  }
  if (Status s =
          CheckParameterFile(*file, model->name(), model->parameters(), params);
      !s.ok()) {
    return s;
  }
  DatasetOptions read_options;
  read_options.where = request.where;
  Result<Dataset> read = ReadDataset(*model, request.input, read_options);
  if (!read.ok()) return read.status();
  const Dataset& data = *read;
  std::vector<std::string> missing;
  const ParameterValues values = MapParameters(*file, data.devices(), &missing);
  if (!missing.empty()) {
    return InvalidInput(params + " has no calibration for " +
                        std::to_string(missing.size()) + " device(s) of " +
                        data.table.name() + " (" + FirstOf(missing) +
                        "): a calibration can test only the devices it was "
                        "fitted for");
  }
  Result<RoundResiduals> round = ResidualsAt(*model, data, values);
  if (!round.ok()) return round.status();

  FaultReport report;
  report.model = model->name();
  report.unit = model->residual_unit();
  report.alpha = options.alpha;
  report.observations = data.size();
  report.lines.reserve(static_cast<size_t>(data.size()));
  for (int64_t i = 0; i < data.size(); ++i) {
    report.lines.push_back(data.table.LineNumber(data.input_row(i)));
  }
  report.calibration = params;
  // σ: given by the weights, the calibration's fit, or the readings.
  RoundTests tests;
  if (request.sigma == NoiseScaleSource::kData) {
    tests = faults_internal::TestRound(*round, options, /*a_priori=*/false);
    tests.global.sigma_source += " from the readings tested";
  } else {
    double sigma = 1;
    std::string source = "a priori (the weights are inverse variances)";
    if (request.sigma == NoiseScaleSource::kCalibration) {
      if (std::isfinite(file->noise_scale) && file->noise_scale > 0) {
        sigma = file->noise_scale;
        source =
            "the calibration fit's robust noise scale (fit/noise_scale "
            "of " +
            params + ")";
      } else if (std::isfinite(file->reduced_chi2) && file->reduced_chi2 > 0) {
        sigma = std::sqrt(file->reduced_chi2);
        source = "sqrt(chi2/dof) of the calibration fit (" + params +
                 " stores no robust noise scale; faults in its data inflate "
                 "this one)";
      } else {
        return InvalidInput(
            params +
            " stores no noise scale of its fit (fit/noise_scale, "
            "fit/reduced_chi2): give --sigma-from-weights or "
            "--sigma-from-data");
      }
    }
    // The weights over σ² make the a-priori test the test at σ.
    RoundResiduals scaled = *round;
    for (double& w : scaled.weight) w /= sigma * sigma;
    tests = faults_internal::TestRound(scaled, options, /*a_priori=*/true);
    tests.global.sigma = sigma;
    tests.global.sigma_source = source;
  }
  report.initial = tests.global;
  report.final_test = tests.global;
  report.reading_threshold = tests.reading_threshold;
  FaultRound only;
  only.global = tests.global;
  report.rounds.push_back(only);
  report.excluded.assign(data.size(), 0);
  report.residual = round->residual;
  report.standardised_residual = tests.w;
  report.redundancy = tests.redundancy;
  int64_t unidentified = 0;
  for (int64_t i = 0; i < data.size(); ++i) {
    const ReadingTest t =
        faults_internal::MakeReadingTest(data, i, *round, tests);
    if (!std::isfinite(round->residual[i])) ++unidentified;
    if (!t.testable) {
      report.untestable.push_back(t);
    } else if (std::abs(t.standardised_residual) > tests.reading_threshold) {
      report.flagged_observations.push_back(t);
    }
  }
  report.notes.push_back(
      "tested against the calibration in " + params +
      ", not refitted: each reading's residual is against that calibration, "
      "there are no exclusion rounds, and the calibration's own uncertainty "
      "is left out");
  if (data.kind == ObservationKind::kEvents) {
    // The events' stimuli are estimated from the readings tested: a faulty
    // reading moves the residuals of the others in its event by w_i / W_e
    // of its error (docs/faults.md).
    report.notes.push_back(
        "each event's stimulus is the mean of the readings tested, so a "
        "faulty reading moves the residuals of the other readings of its "
        "event too, and a device that steps or drifts can make the devices "
        "it shares events with look noisy; faults without --params (which "
        "excludes and refits) tells them apart");
  }
  // What leaving the calibration's uncertainty out costs: on average over
  // readings like its own, a new residual's variance is larger by
  // 1 + unknowns / observations of its fit.
  if (std::isfinite(file->fit_unknowns) && file->fit_observations > 0 &&
      file->fit_unknowns / file->fit_observations > 0.02) {
    report.notes.push_back(
        "the calibration fitted " + FormatShortest(file->fit_unknowns) +
        " unknowns on " + FormatShortest(file->fit_observations) +
        " observations: its own uncertainty makes a new reading's residual "
        "variance larger by about " +
        FormatSignificant(1 + file->fit_unknowns / file->fit_observations, 3) +
        " on average, which these tests leave out (they flag too readily)");
  }
  if (unidentified > 0) {
    report.notes.push_back(
        std::to_string(unidentified) + " reading(s) need a parameter that " +
        params +
        " leaves unidentified (or that gives them no finite value): "
        "listed as untestable");
  }
  // Devices, most significant first; each flagged role takes its readings
  // out of the later roles' tests (as DetectFaults does).
  const std::vector<DeviceRole> roles = faults_internal::DeviceRoles(data);
  const std::vector<double> raw = faults_internal::RawValues(data);
  const std::vector<double> times = data.kind == ObservationKind::kEvents
                                        ? data.events.order
                                        : std::vector<double>{};
  const std::vector<uint8_t> stuck = faults_internal::StuckDevices(data);
  const double device_level = faults_internal::SidakLevel(
      options.alpha, static_cast<int64_t>(roles.size()));
  std::vector<double> first_p(roles.size());
  std::vector<size_t> order(roles.size());
  for (size_t k = 0; k < roles.size(); ++k) {
    order[k] = k;
    first_p[k] = faults_internal::TestDeviceRole(roles[k], *round, tests, raw,
                                                 times, stuck[roles[k].device])
                     .p_value;
  }
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return first_p[a] < first_p[b]; });
  RoundTests masked = tests;
  for (size_t k : order) {
    const DeviceRole& role = roles[k];
    DeviceTest t = faults_internal::TestDeviceRole(role, *round, masked, raw,
                                                   times, stuck[role.device]);
    if (t.readings == 0 || !(t.p_value < device_level)) continue;
    t.id = data.devices().name(role.device);
    t.role = faults_internal::RoleName(*model, role.role);
    t.effect_unit =
        t.kind == "gain" ? report.unit + " per unit of reading" : report.unit;
    report.flagged_devices.push_back(t);
    for (int64_t i : role.readings) masked.testable[i] = 0;
  }
  std::sort(report.flagged_devices.begin(), report.flagged_devices.end(),
            [](const DeviceTest& a, const DeviceTest& b) {
              return a.p_value < b.p_value;
            });
  return report;
}

}  // namespace macrocal
