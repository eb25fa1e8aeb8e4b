#include "macrocal/calibration.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "calibration/auto_calibration.h"
#include "calibration/plausibility.h"
#include "calibration/stage_solver.h"
#include "macrocal/number_format.h"
#include "macrocal/observation_graph.h"
#include "macrocal/parameter_mapping.h"
#include "macrocal/robust_loss.h"
#include "macrocal/sparse_least_squares.h"
#include "result_checks.h"

namespace macrocal {

using calibration_internal::FinishResiduals;
using calibration_internal::MostObserved;
using calibration_internal::ResolveUserConstraints;
using calibration_internal::RoleTreatment;
using calibration_internal::SolveNonlinearStage;
using calibration_internal::Stage;
using calibration_internal::StageOutcome;
using calibration_internal::StageSolver;
using calibration_internal::UserConstraints;

ParameterValues DefaultValues(const Model& model, int32_t num_devices) {
  std::vector<double> defaults;
  for (const auto& spec : model.parameters()) {
    defaults.push_back(spec.default_value);
  }
  ParameterValues values(num_devices, defaults);
  for (int s : model.constraints().fixed_slots) {
    for (int32_t d = 0; d < num_devices; ++d) {
      values.set_status(d, s, ParameterStatus::kFixed);
    }
  }
  return values;
}

Result<CalibrationResult> Calibrate(const Model& model,
                                    const PairObservations& observations,
                                    const CalibrationOptions& options) {
  if (Status s = options.Validate(); !s.ok()) return s;
  CalibrationResult result;
  result.method = options.method;
  result.gauge_policy = options.gauge;
  result.loss = options.loss;
  result.values = DefaultValues(model, observations.devices.size());
  if (options.method == Method::kNone) {
    result.stages.push_back("none: every device keeps its default parameters");
    DesignRows rows;
    if (observations.has_reference() &&
        model.Linearize(observations, result.values, &rows).ok()) {
      FinishResiduals(observations, rows, &result);
    }
    return result;
  }
  for (const std::string* id :
       {&options.reference, &options.reference_receiver}) {
    if (!id->empty() && observations.devices.Find(*id) < 0) {
      return Status(StatusCode::kNotFound, "reference device '" + *id +
                                               "' is not in the observations");
    }
  }
  if (!options.reference.empty() && options.gauge == GaugePolicy::kSumToZero &&
      options.method != Method::kIterative) {
    result.notes.push_back("the reference device '" + options.reference +
                           "' is not used: the sum-to-zero gauge has none "
                           "(the reference gauge uses it)");
  }
  ReportProgress(options.progress, "assembling", 0.0);
  Result<UserConstraints> resolved =
      ResolveUserConstraints(model, observations, options, &result.values);
  if (!resolved.ok()) return resolved.status();
  const UserConstraints& user = *resolved;
  for (const std::string& note : user.notes) result.notes.push_back(note);
  DesignRows rows;
  if (Status s = model.Linearize(observations, result.values, &rows); !s.ok()) {
    return s;
  }
  if (options.method == Method::kAuto) {
    if (observations.size() == 0) {
      return InvalidInput("there are no observations to calibrate from");
    }
    if (options.loss != Loss::kSquared) {
      return InvalidArgument(
          "method 'auto' solves a quadratic program: it takes no robust loss "
          "(--loss squared)");
    }
    if (options.gauge != GaugePolicy::kSumToZero ||
        !options.reference.empty()) {
      result.notes.push_back(
          "auto: the gauge options are not used: the pulls toward the "
          "defaults fix every direction the data cannot see");
    }
    if (Status s = calibration_internal::CalibrateAuto(model, observations,
                                                       rows, user, &result);
        !s.ok()) {
      return s;
    }
    ReportProgress(options.progress, "finishing", 1.0);
    if (Status s = CheckFiniteResult(model, observations, result); !s.ok()) {
      return s;
    }
    calibration_internal::CheckPlausibleValues(model, observations, &result);
    AddPlausibilityNotes(model, observations, &result);
    return result;
  }
  if (rows.target.empty()) {
    return InvalidArgument(std::string("method '") + ToString(options.method) +
                           "' needs known answers (column '" +
                           model.columns().reference +
                           "'), which these observations do not have");
  }
  if (observations.size() == 0) {
    return InvalidInput("there are no observations to calibrate from");
  }
  const auto& specs = model.parameters();
  const std::vector<std::string> roles = model.roles();
  // Role-wise methods cannot treat one role differently from the other when
  // the model ties slots of both roles together.
  if (options.method == Method::kIterative || options.method == Method::kMean) {
    for (const auto& group : model.constraints().tied_slots) {
      for (int s : group) {
        if (specs[s].role != specs[group[0]].role) {
          return InvalidArgument(
              std::string("method '") + ToString(options.method) +
              "' calibrates " + roles[1] + "s and " + roles[0] +
              "s separately; it cannot be used when " + roles[0] + " and " +
              roles[1] + " parameters are tied into one");
        }
      }
    }
  }

  std::vector<Stage> stages;
  switch (options.method) {
    case Method::kNone:
      break;
    case Method::kReference:
      return InvalidArgument(
          "method 'reference' (chained) is for event models; pair models "
          "take none, uniform, iterative, mean, joint or auto");
    case Method::kAuto:  // solved above
      break;
    case Method::kUniform: {
      Stage s;
      s.description = "uniform: one set of parameters shared by all devices";
      s.role[0] = s.role[1] = RoleTreatment::kShared;
      stages.push_back(std::move(s));
      break;
    }
    case Method::kJoint: {
      Stage s;
      s.description = "joint: all parameters of all devices at once";
      stages.push_back(std::move(s));
      break;
    }
    case Method::kMean: {
      Stage s;
      s.description = "mean: every " + roles[1] + " against all " + roles[0] +
                      "s at their defaults";
      s.role[0] = RoleTreatment::kFixed;
      s.unreached_keep_default = true;
      stages.push_back(std::move(s));
      break;
    }
    case Method::kIterative: {
      const int32_t a = options.reference.empty()
                            ? MostObserved(observations, 0, {})
                            : observations.devices.Find(options.reference);
      std::vector<uint8_t> heard(observations.devices.size(), 0);
      for (int64_t i = 0; i < observations.size(); ++i) {
        if (observations.source[i] == a) heard[observations.target[i]] = 1;
      }
      if (a < 0 || std::count(heard.begin(), heard.end(), 1) == 0) {
        return Status(StatusCode::kUnidentifiable,
                      "iterative: the reference " + roles[0] +
                          (a < 0 ? std::string(" has no observations")
                                 : " '" + observations.devices.name(a) +
                                       "' reaches no " + roles[1]));
      }
      int32_t b = options.reference_receiver.empty()
                      ? MostObserved(observations, 1, heard)
                      : observations.devices.Find(options.reference_receiver);
      if (!heard[b]) {
        return Status(StatusCode::kInvalidArgument,
                      "iterative: the reference " + roles[1] + " '" +
                          observations.devices.name(b) +
                          "' never hears the "
                          "reference " +
                          roles[0] + " '" + observations.devices.name(a) + "'");
      }
      Stage first;
      first.description = "iterative 1/2: every " + roles[1] +
                          " against reference " + roles[0] + " " +
                          observations.devices.name(a);
      first.role[0] = RoleTreatment::kFixed;
      first.unreached_keep_default = true;
      first.mask.assign(observations.size(), 0);
      for (int64_t i = 0; i < observations.size(); ++i) {
        first.mask[i] = observations.source[i] == a;
      }
      Stage second;
      second.description = "iterative 2/2: every " + roles[0] +
                           " against reference " + roles[1] + " " +
                           observations.devices.name(b);
      second.role[1] = RoleTreatment::kFixed;
      second.unreached_keep_default = true;
      second.fixed_devices = {a};
      second.mask.assign(observations.size(), 0);
      for (int64_t i = 0; i < observations.size(); ++i) {
        second.mask[i] = observations.target[i] == b;
      }
      stages.push_back(std::move(first));
      stages.push_back(std::move(second));
      break;
    }
  }

  if (options.uncertainty != UncertaintyMode::kOff) {
    ParameterUncertainty& u = result.uncertainty;
    const size_t cells =
        static_cast<size_t>(observations.devices.size()) * specs.size();
    u.num_slots = static_cast<int>(specs.size());
    u.sigma.assign(cells, std::numeric_limits<double>::quiet_NaN());
    u.covariance.assign(cells * specs.size(),
                        std::numeric_limits<double>::quiet_NaN());
  }
  const bool initialised =
      model.nonlinear() && options.method == Method::kJoint;
  if (initialised) {
    if (Status s = model.InitialValues(observations, &result.values); !s.ok()) {
      return s;
    }
  }
  // A nonlinear model's linearisation can be singular where the optimum is
  // not: its stages are solved strictly first, and only where that fails
  // (after the restart from the defaults) with weak corners allowed.
  CalibrationOptions strict_options = options;
  strict_options.strict = true;
  // Every solve of a stage (a nonlinear model's Gauss–Newton iterations,
  // the restart) eliminates in the order the first one found, unless the
  // caller keeps the orders.
  CalibrationOptions relaxed_options = options;
  EliminationOrders own_orders;
  if (options.elimination_orders == nullptr) {
    strict_options.elimination_orders = &own_orders;
    relaxed_options.elimination_orders = &own_orders;
  }
  for (size_t k = 0; k < stages.size(); ++k) {
    const Stage& stage = stages[k];
    ReportProgress(options.progress, "solving",
                   static_cast<double>(k) / static_cast<double>(stages.size()));
    std::string summary;
    Result<StageOutcome> outcome =
        model.nonlinear()
            ? SolveNonlinearStage(model, observations, stage, strict_options,
                                  user, &result.values, &result.notes,
                                  &result.uncertainty, &summary)
            : StageSolver(model, observations, rows, options, &result.values,
                          &result.notes, &result.uncertainty, user)
                  .Solve(stage);
    if (initialised && !outcome.ok() &&
        outcome.status().code() == StatusCode::kUnidentifiable) {
      // The model's starting values can sit where its linearisation is
      // singular; restart from the defaults and say so.
      result.notes.push_back(
          "the linearisation at the model's starting values is "
          "rank-deficient beyond the declared gauge (" +
          outcome.status().message() +
          "); the fit was restarted from the default values");
      result.values = DefaultValues(model, observations.devices.size());
      if (Status s = model.RestartValues(observations, &result.values);
          !s.ok()) {
        return s;
      }
      if (Result<UserConstraints> again = ResolveUserConstraints(
              model, observations, options, &result.values);
          !again.ok()) {
        return again.status();
      }
      outcome = SolveNonlinearStage(model, observations, stage, relaxed_options,
                                    user, &result.values, &result.notes,
                                    &result.uncertainty, &summary);
    } else if (model.nonlinear() && !options.strict && !outcome.ok() &&
               outcome.status().code() == StatusCode::kUnidentifiable) {
      outcome = SolveNonlinearStage(model, observations, stage, relaxed_options,
                                    user, &result.values, &result.notes,
                                    &result.uncertainty, &summary);
    }
    if (!outcome.ok()) return outcome.status();
    result.stages.push_back(stage.description + summary);
    result.gauge = std::move(outcome->gauge);
    result.statistics = outcome->statistics;
    result.robust_weight = std::move(outcome->robust_weight);
    for (UnidentifiedPart& part : outcome->unidentified_parts) {
      result.unidentified_parts.push_back(std::move(part));
    }
  }
  if (result.uncertainty.available &&
      (stages.size() > 1 || options.method == Method::kMean)) {
    result.notes.push_back(
        std::string("uncertainty: the ") + ToString(options.method) +
        " method's standard errors are conditional on the parameters it "
        "holds at their defaults or took from an earlier stage");
  }
  if (model.nonlinear()) {
    // Residuals of the nonlinear model: exact at the final values.
    if (Status s = model.Linearize(observations, result.values, &rows);
        !s.ok()) {
      return s;
    }
  }
  ReportProgress(options.progress, "solving", 1.0);
  ReportProgress(options.progress, "finishing", 0.0);
  FinishResiduals(observations, rows, &result);
  if (Status s = CheckFiniteResult(model, observations, result); !s.ok()) {
    return s;
  }
  calibration_internal::CheckPlausibleValues(model, observations, &result);
  AddPlausibilityNotes(model, observations, &result);
  return result;
}

}  // namespace macrocal
