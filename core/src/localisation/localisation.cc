#include "macrocal/localisation.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <utility>

#include "localisation/geometry_checks.h"
#include "localisation/localised_model.h"
#include "localisation/start_positions.h"
#include "macrocal/number_format.h"
#include "macrocal/observation_graph.h"

namespace macrocal {
namespace {

using localisation_internal::LocalisedModel;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr const char* kAxes[3] = {"x", "y", "z"};
// Rounds of calibration and positions in turn, per method.
constexpr int kMaxRounds = 50;

// The fit of the localised model in terms of the wrapped model's slots.
CalibrationResult InnerResult(const LocalisedModel& model,
                              CalibrationResult fit) {
  const int dim = model.dimension();
  const int inner = model.inner().num_parameters();
  const int all = dim + inner;
  CalibrationResult out = std::move(fit);
  const ParameterValues values = out.values;
  out.values = model.InnerValues(values);
  ParameterUncertainty& u = out.uncertainty;
  if (u.num_slots == all) {
    const size_t n = static_cast<size_t>(values.num_devices());
    std::vector<double> sigma(n * inner), covariance(n * inner * inner);
    for (size_t d = 0; d < n; ++d) {
      for (int a = 0; a < inner; ++a) {
        sigma[d * inner + a] = u.sigma[d * all + dim + a];
        for (int b = 0; b < inner; ++b) {
          covariance[(d * inner + a) * inner + b] =
              u.covariance[(d * all + dim + a) * all + dim + b];
        }
      }
    }
    u.sigma = std::move(sigma);
    u.covariance = std::move(covariance);
    u.num_slots = inner;
  }
  return out;
}

PositionEstimates Positions(const LocalisedModel& model,
                            const CalibrationResult& fit,
                            const std::vector<double>& known) {
  const int dim = model.dimension();
  const ParameterValues& v = fit.values;
  PositionEstimates out;
  out.dimension = dim;
  const size_t n = static_cast<size_t>(v.num_devices());
  out.position.assign(n * dim, kNaN);
  out.sigma.assign(n * dim, kNaN);
  out.status.assign(n, PositionStatus::kEstimated);
  const bool have_sigma =
      fit.uncertainty.available && fit.uncertainty.num_slots == v.num_slots();
  for (size_t d = 0; d < n; ++d) {
    const int32_t device = static_cast<int32_t>(d);
    bool usable = true;
    for (int a = 0; a < dim; ++a) {
      const ParameterStatus s = v.status(device, a);
      usable &=
          s == ParameterStatus::kEstimated || s == ParameterStatus::kAnchored;
    }
    if (std::isfinite(known[d * dim])) {
      out.status[d] = PositionStatus::kAnchor;
    } else if (!usable) {
      out.status[d] = PositionStatus::kUnidentified;
      continue;
    }
    for (int a = 0; a < dim; ++a) {
      out.position[d * dim + a] = v.value(device, a);
      out.sigma[d * dim + a] =
          out.status[d] == PositionStatus::kAnchor
              ? 0.0
              : (have_sigma ? fit.uncertainty.Sigma(device, a) : kNaN);
    }
  }
  return out;
}

// Block coordinate descent from the start (header comment of
// localisation.h): calibration given the positions (the model's joint fit,
// the distances between the positions as truth), then the positions given
// the calibrated distances (Levenberg–Marquardt); until the range misfit
// stops falling. Returns the rounds done; `calibration` gets the values of
// the last round (the defaults where it has none).
int AlternateFromStart(const Model& model, const PairObservations& obs,
                       const CalibrationOptions& options, Method method,
                       int dim, const std::vector<double>& anchor,
                       std::vector<double>* position, double* cost,
                       ParameterValues* calibration) {
  constexpr double kRelativeDecrease = 1e-6;
  CalibrationOptions alternate = options;
  alternate.method = method;
  alternate.uncertainty = UncertaintyMode::kOff;
  alternate.progress = nullptr;
  alternate.strict = false;
  alternate.elimination_orders = nullptr;
  int rounds = 0;
  for (; rounds < kMaxRounds; ++rounds) {
    PairObservations placed = obs;
    placed.reference.assign(static_cast<size_t>(obs.size()), kNaN);
    std::vector<uint8_t> keep(static_cast<size_t>(obs.size()), 0);
    for (int64_t i = 0; i < obs.size(); ++i) {
      double sum = 0;
      for (int a = 0; a < dim; ++a) {
        const double delta =
            (*position)[static_cast<size_t>(obs.source[i]) * dim + a] -
            (*position)[static_cast<size_t>(obs.target[i]) * dim + a];
        sum += delta * delta;
      }
      placed.reference[i] = std::sqrt(sum);
      keep[i] = std::isfinite(placed.reference[i]) && placed.reference[i] > 0;
    }
    Result<CalibrationResult> fit =
        Calibrate(model, placed.Subset(keep), alternate);
    if (!fit.ok()) break;
    const std::vector<double> calibrated = model.Calibrate(obs, fit->values);
    std::vector<double> trial = *position;
    const double next = localisation_internal::RefinePositions(
        localisation_internal::PairMeanDistances(obs, calibrated), dim, anchor,
        &trial);
    if (!(next < *cost)) break;
    const bool small = *cost - next < kRelativeDecrease * *cost;
    *position = std::move(trial);
    *cost = next;
    const ParameterValues defaults = DefaultValues(model, obs.devices.size());
    for (int32_t d = 0; d < obs.devices.size(); ++d) {
      for (int s = 0; s < model.num_parameters(); ++s) {
        const double v = fit->values.value(d, s);
        calibration->value(d, s) = std::isfinite(v) ? v : defaults.value(d, s);
      }
    }
    if (small) {
      ++rounds;
      break;
    }
  }
  return rounds;
}

// The start's calibration: the model fitted by the uniform method (one
// value per parameter for every device) to the rows between two anchors,
// whose distance is known, and given to every device; the defaults when
// fewer than 3 such rows are there or the fit fails. `unit_note` gets a
// warning when those distances and the uncalibrated readings differ by a
// factor over 5 (the positions are likely in another unit).
ParameterValues AnchorCalibration(const Model& model,
                                  const PairObservations& obs,
                                  const CalibrationOptions& options, int dim,
                                  const std::vector<double>& anchor,
                                  std::string* note, std::string* unit_note) {
  const int32_t n = obs.devices.size();
  ParameterValues values = DefaultValues(model, n);
  PairObservations between = obs;
  between.reference.assign(static_cast<size_t>(obs.size()), kNaN);
  std::vector<uint8_t> keep(static_cast<size_t>(obs.size()), 0);
  int64_t rows = 0;
  int32_t example = -1;
  for (int64_t i = 0; i < obs.size(); ++i) {
    const size_t s = static_cast<size_t>(obs.source[i]) * dim;
    const size_t t = static_cast<size_t>(obs.target[i]) * dim;
    if (!std::isfinite(anchor[s]) || !std::isfinite(anchor[t])) continue;
    double sum = 0;
    for (int a = 0; a < dim; ++a) {
      sum += (anchor[s + a] - anchor[t + a]) * (anchor[s + a] - anchor[t + a]);
    }
    if (!(sum > 0)) continue;
    between.reference[i] = std::sqrt(sum);
    keep[i] = 1;
    ++rows;
    example = obs.source[i];
  }
  *note = "positions: the start uses the uncalibrated distances (" +
          std::to_string(rows) +
          " rows between anchors, fewer than 3 for a uniform calibration)";
  if (rows == 0) return values;
  // The anchors' distances against the uncalibrated readings: a median
  // ratio far from 1 is most likely positions in another unit.
  {
    const std::vector<double> raw = model.Calibrate(obs, values);
    std::vector<double> ratio;
    for (int64_t i = 0; i < obs.size(); ++i) {
      if (keep[i] && raw[i] > 0 && std::isfinite(raw[i]))
        ratio.push_back(between.reference[i] / raw[i]);
    }
    if (!ratio.empty()) {
      std::nth_element(ratio.begin(), ratio.begin() + ratio.size() / 2,
                       ratio.end());
      const double median = ratio[ratio.size() / 2];
      if (!(median > 0.2 && median < 5)) {
        *unit_note =
            "positions: the distances between the anchors are about " +
            FormatSignificant(median, 3) + " times their uncalibrated " +
            "readings (median over " + std::to_string(ratio.size()) +
            " rows): check that the positions file is in the unit of the "
            "truth (" +
            model.calibrated_unit() + ")";
      }
    }
  }
  if (rows < 3) return values;
  CalibrationOptions uniform = options;
  uniform.method = Method::kUniform;
  uniform.uncertainty = UncertaintyMode::kOff;
  uniform.progress = nullptr;
  uniform.elimination_orders = nullptr;
  Result<CalibrationResult> fit =
      Calibrate(model, between.Subset(keep), uniform);
  if (!fit.ok()) {
    *note =
        "positions: the start uses the uncalibrated distances (the "
        "uniform calibration on the " +
        std::to_string(rows) +
        " rows between anchors failed: " + fit.status().message() + ")";
    return values;
  }
  for (int s = 0; s < model.num_parameters(); ++s) {
    if (!fit->values.usable(example, s)) continue;
    const double v = fit->values.value(example, s);
    if (!std::isfinite(v)) continue;
    for (int32_t d = 0; d < n; ++d) values.value(d, s) = v;
  }
  *note =
      "positions: the start uses distances calibrated by the uniform "
      "method on the " +
      std::to_string(rows) + " rows between anchors";
  return values;
}

}  // namespace

Result<LocalisationResult> CalibrateWithPositions(
    const Model& model, const PairObservations& obs,
    const KnownPositions& known, const CalibrationOptions& options) {
  if (!model.reference_is_distance()) {
    return InvalidArgument(
        "--positions: the known answers of model '" + model.name() +
        "' (with these options) are not distances between its two devices; "
        "joint localisation needs a model whose truth is that distance");
  }
  if (options.method != Method::kJoint) {
    return InvalidArgument(
        std::string("--positions fits positions and calibration together by "
                    "the joint method; use --method joint (not ") +
        ToString(options.method) + ")");
  }
  const int dim = known.dimension;
  const int32_t n = obs.devices.size();
  std::vector<double> anchor(static_cast<size_t>(n) * dim, kNaN);
  std::vector<std::string> notes;
  int64_t anchors = 0, unused = 0;
  std::string unused_names;
  for (int64_t i = 0; i < known.size(); ++i) {
    const int32_t d = obs.devices.Find(known.device[i]);
    if (d < 0) {
      if (++unused <= 5) {
        unused_names += (unused > 1 ? ", " : "") + known.device[i];
      }
      continue;
    }
    ++anchors;
    for (int a = 0; a < dim; ++a) {
      anchor[static_cast<size_t>(d) * dim + a] = known.coordinate(i, a);
    }
  }
  if (known.size() == 0) {
    return InvalidArgument(known.name + ": the positions file lists no device");
  }
  if (anchors == 0) {
    return InvalidArgument(known.name + ": none of its " +
                           std::to_string(known.size()) +
                           " devices is in the observations");
  }
  const std::string left_out =
      unused == 0 ? std::string()
                  : std::to_string(unused) + " device(s) of " + known.name +
                        " are in no observation and were left out (" +
                        unused_names + (unused > 5 ? ", ..." : "") + ")";
  const ObservationGraph graph(obs);
  const std::vector<std::vector<int32_t>> components = graph.Components();
  if (Status s = localisation_internal::CheckAnchors(components, obs.devices,
                                                     dim, anchor);
      !s.ok()) {
    // A mistyped anchor id is a likely cause: say which were left out.
    if (left_out.empty()) return s;
    return Status(s.code(), s.message() + "; " + left_out, s.devices());
  }
  notes.push_back("positions: " + std::to_string(anchors) + " anchors from " +
                  known.name + ", " + std::to_string(n - anchors) +
                  " devices to place, " + std::to_string(dim) +
                  "-D, in the unit of the truth (" + model.calibrated_unit() +
                  "); the truth column is not used");
  if (!left_out.empty()) notes.push_back("positions: " + left_out);
  std::string calibration_note, unit_note;
  ParameterValues start_values = AnchorCalibration(
      model, obs, options, dim, anchor, &calibration_note, &unit_note);
  notes.push_back(calibration_note);
  if (!unit_note.empty()) notes.push_back(unit_note);
  const std::vector<localisation_internal::PairDistance> pairs =
      localisation_internal::PairMeanDistances(
          obs, model.Calibrate(obs, start_values));
  for (std::string& note :
       localisation_internal::RigidityNotes(pairs, obs.devices, dim, anchor)) {
    notes.push_back(std::move(note));
  }
  {
    // Free unknowns per device: one per group of tied slots, none for
    // fixed or network-wide (shared) slots.
    const ParameterConstraints c = model.constraints();
    std::vector<int> group(static_cast<size_t>(model.num_parameters()));
    for (int s = 0; s < model.num_parameters(); ++s) group[s] = s;
    for (const std::vector<int>& tied : c.tied_slots) {
      for (int s : tied) group[s] = tied.front();
    }
    std::set<int> free_groups(group.begin(), group.end());
    for (int s : c.fixed_slots) free_groups.erase(group[s]);
    for (int s : c.shared_slots) free_groups.erase(group[s]);
    const int unknowns = dim + static_cast<int>(free_groups.size());
    for (std::string& note :
         localisation_internal::RedundancyNotes(obs, dim, anchor, unknowns)) {
      notes.push_back(std::move(note));
    }
  }
  Result<localisation_internal::StartPositions> start =
      localisation_internal::FindStartPositions(pairs, components, dim, anchor);
  if (!start.ok()) return start.status();
  for (std::string& note : start->notes) notes.push_back(std::move(note));
  std::vector<double> start_position = start->position;
  // The start's misfit had its own affine map of the ranges: the first
  // round is taken whatever its misfit.
  double cost = std::numeric_limits<double>::infinity();
  const int uniform_rounds =
      AlternateFromStart(model, obs, options, Method::kUniform, dim, anchor,
                         &start_position, &cost, &start_values);
  const int joint_rounds =
      AlternateFromStart(model, obs, options, Method::kJoint, dim, anchor,
                         &start_position, &cost, &start_values);
  const auto rounds = [](int r) {
    return std::to_string(r) + (r == kMaxRounds ? " (the limit)" : "");
  };
  notes.push_back(
      "positions: then calibration and positions in turn, " +
      rounds(uniform_rounds) + " round(s) with the uniform method and " +
      rounds(joint_rounds) +
      " with the joint method; sum of squared calibrated range misfits " +
      FormatSignificant(cost, 4) + ", before the joint fit of both");
  for (double& p : start_position) {
    if (!std::isfinite(p)) p = 0;  // in no pair: reported unidentified
  }
  const LocalisedModel localised(model, dim, model.calibrated_unit(),
                                 std::move(start_position),
                                 std::move(start_values));
  CalibrationOptions fit_options = options;
  // A hold of a whole device ("DEV", "*") means its calibration
  // parameters, not its position.
  std::vector<HeldParameter> holds;
  for (const HeldParameter& h : options.hold) {
    if (!h.parameter.empty()) {
      holds.push_back(h);
      continue;
    }
    for (const ParameterSpec& s : model.parameters()) {
      holds.push_back(HeldParameter{h.device, s.name, h.value});
    }
  }
  fit_options.hold = std::move(holds);
  for (int32_t d = 0; d < n; ++d) {
    if (!std::isfinite(anchor[static_cast<size_t>(d) * dim])) continue;
    for (int a = 0; a < dim; ++a) {
      fit_options.hold.push_back(
          HeldParameter{obs.devices.name(d), kAxes[a],
                        anchor[static_cast<size_t>(d) * dim + a]});
    }
  }
  Result<CalibrationResult> fit = Calibrate(localised, obs, fit_options);
  if (!fit.ok()) return fit.status();
  LocalisationResult out;
  out.positions = Positions(localised, *fit, anchor);
  out.calibration = InnerResult(localised, std::move(fit).value());
  notes.insert(notes.end(), out.calibration.notes.begin(),
               out.calibration.notes.end());
  out.calibration.notes = std::move(notes);
  return out;
}

}  // namespace macrocal
