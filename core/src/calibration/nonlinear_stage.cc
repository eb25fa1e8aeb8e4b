#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "calibration/stage_solver.h"
#include "macrocal/number_format.h"
#include "macrocal/observation_graph.h"
#include "macrocal/parameter_mapping.h"
#include "macrocal/robust_loss.h"
#include "macrocal/sparse_least_squares.h"
#include "result_checks.h"

namespace macrocal::calibration_internal {

// χ² of the model at `values`: Σ w·ρ·r² over the rows whose weight ρ in
// `row_weight` is finite (the rows the stage used, ρ its robust weight) and
// whose parameters are usable. The linearisation at `values` is exact there.
Result<double> NonlinearChi2(const Model& model, const PairObservations& obs,
                             const std::vector<double>& row_weight,
                             const ParameterValues& values,
                             DesignRows* scratch) {
  if (Status s = model.Linearize(obs, values, scratch); !s.ok()) return s;
  const int width = scratch->num_terms();
  double chi2 = 0;
  for (int64_t i = 0; i < obs.size(); ++i) {
    if (!std::isfinite(row_weight[i])) continue;
    double prediction = scratch->offset[i];
    bool usable = true;
    for (int k = 0; k < width && usable; ++k) {
      const Term& term = scratch->terms[k];
      const int32_t d = term.endpoint == 0 ? obs.source[i] : obs.target[i];
      usable = values.usable(d, term.slot);
      prediction +=
          scratch->coefficients[i * width + k] * values.value(d, term.slot);
    }
    if (!usable) continue;
    const double r = prediction - scratch->target[i];
    chi2 += obs.weight_of(i) * row_weight[i] * r * r;
  }
  return chi2;
}

// One stage of a nonlinear model: Gauss–Newton with step halving on χ²
// (calibration.h). Each iteration linearises at the current values and lets
// StageSolver solve the stage (mapping, holds, gauge, IRLS) for new values;
// the step from the current to the new values is accepted when χ² of the
// nonlinear model does not grow, else halved. Notes are those of the last
// accepted linear solve; `summary` says how the iteration ended.
Result<StageOutcome> SolveNonlinearStage(
    const Model& model, const PairObservations& obs, const Stage& stage,
    const CalibrationOptions& options, const UserConstraints& user,
    ParameterValues* values, std::vector<std::string>* notes,
    ParameterUncertainty* uncertainty, std::string* summary) {
  constexpr int kMaxHalvings = 30;
  constexpr double kChi2Tolerance = 1e-10;
  constexpr double kStepTolerance = 1e-9;
  ParameterValues current = *values;
  StageOutcome accepted;
  std::vector<std::string> accepted_notes;
  ParameterUncertainty accepted_uncertainty;
  int iterations = 0, halvings = 0;
  std::string criterion, stopped;
  double chi2 = 0;
  DesignRows rows, scratch;
  for (int it = 0; it < std::max(1, options.max_nonlinear_iterations); ++it) {
    if (Status s = model.Linearize(obs, current, &rows); !s.ok()) return s;
    ParameterValues trial = current;
    std::vector<std::string> trial_notes;
    // The covariance of the linearisation at the accepted iterate is the
    // Gauss-Newton covariance once the steps have converged.
    ParameterUncertainty trial_uncertainty = *uncertainty;
    StageSolver solver(model, obs, rows, options, &trial, &trial_notes,
                       &trial_uncertainty, user);
    Result<StageOutcome> outcome = solver.Solve(stage);
    if (!outcome.ok()) {
      // A linearisation can be singular where the optimum is not (a kink
      // of a piecewise model): keep the last accepted iterate, say why.
      if (iterations == 0 ||
          outcome.status().code() != StatusCode::kUnidentifiable) {
        return outcome.status();
      }
      stopped = "the linearisation at iterate " + std::to_string(iterations) +
                " is rank-deficient beyond the declared gauge (" +
                outcome.status().message() + ")";
      break;
    }
    ++iterations;
    const std::vector<double>& row_weight = outcome->robust_weight;
    Result<double> before =
        NonlinearChi2(model, obs, row_weight, current, &scratch);
    if (!before.ok()) return before.status();
    ParameterValues candidate = trial;
    double after = *before;
    double alpha = 1;
    bool reduced = false;
    for (int h = 0; h <= kMaxHalvings; ++h) {
      for (int32_t d = 0; d < current.num_devices(); ++d) {
        for (int s = 0; s < current.num_slots(); ++s) {
          candidate.value(d, s) =
              current.value(d, s) +
              alpha * (trial.value(d, s) - current.value(d, s));
        }
      }
      Result<double> c =
          NonlinearChi2(model, obs, row_weight, candidate, &scratch);
      if (!c.ok()) return c.status();
      if (*c <= *before) {
        after = *c;
        reduced = true;
        break;
      }
      alpha /= 2;
      ++halvings;
    }
    if (!reduced) {
      // Keep the current values (with the statuses of this solve).
      for (int32_t d = 0; d < current.num_devices(); ++d) {
        for (int s = 0; s < current.num_slots(); ++s) {
          candidate.value(d, s) = current.value(d, s);
        }
      }
    }
    double step = 0;
    for (int32_t d = 0; d < current.num_devices(); ++d) {
      for (int s = 0; s < current.num_slots(); ++s) {
        step = std::max(step,
                        std::abs(candidate.value(d, s) - current.value(d, s)) /
                            (1 + std::abs(current.value(d, s))));
      }
    }
    current = std::move(candidate);
    accepted = std::move(outcome).value();
    accepted_notes = std::move(trial_notes);
    accepted_uncertainty = std::move(trial_uncertainty);
    chi2 = after;
    if (!reduced) {
      criterion = "no step along the Gauss-Newton direction reduces chi2";
      break;
    }
    if (*before - after <= kChi2Tolerance * *before) {
      criterion = "chi2 changed by less than 1e-10 relative";
      break;
    }
    if (step <= kStepTolerance) {
      criterion = "no parameter moved by more than 1e-9 (1 + |value|)";
      break;
    }
  }
  *values = std::move(current);
  if (iterations > 0) *uncertainty = std::move(accepted_uncertainty);
  for (std::string& note : accepted_notes) notes->push_back(std::move(note));
  FitStatistics& st = accepted.statistics;
  st.nonlinear_iterations = iterations;
  st.step_halvings = halvings;
  st.nonlinear_converged = !criterion.empty();
  st.termination = st.nonlinear_converged ? Termination::kConverged
                                          : Termination::kIterationLimit;
  st.weighted_rss = st.chi2 = chi2;
  st.reduced_chi2 = st.degrees_of_freedom > 0
                        ? chi2 / static_cast<double>(st.degrees_of_freedom)
                        : 0.0;
  *summary = " (Gauss-Newton: " + std::to_string(iterations) + " iterations, " +
             std::to_string(halvings) + " step halvings; " +
             (criterion.empty()
                  ? "not converged within " + std::to_string(iterations) +
                        " iterations, the last iterate is reported"
                  : "converged: " + criterion) +
             ")";
  if (!stopped.empty()) {
    *summary = " (Gauss-Newton: " + std::to_string(iterations) +
               " iterations, " + std::to_string(halvings) +
               " step halvings; stopped: the linearisation became singular)";
    notes->push_back(stage.description + ": Gauss-Newton stopped: " + stopped +
                     "; the last accepted iterate is reported");
  } else if (criterion.empty()) {
    notes->push_back(stage.description +
                     ": Gauss-Newton did not converge "
                     "within " +
                     std::to_string(iterations) +
                     " iterations; the last iterate is reported");
  }
  return accepted;
}

}  // namespace macrocal::calibration_internal
