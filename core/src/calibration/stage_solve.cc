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

Status StageSolver::UnidentifiableError(
    const SparseRows& reduced, const std::vector<int32_t>& dependent,
    const std::vector<int32_t>& expand) const {
  std::vector<std::string> devices;
  std::string names;
  const size_t shown = std::min<size_t>(dependent.size(), 5);
  for (size_t i = 0; i < shown; ++i) {
    const int32_t u = expand[dependent[i]];
    names += (i ? ", " : "") + UnknownName(u);
    devices.push_back(DeviceOf(u));
  }
  if (dependent.size() > shown) {
    names += " and " + std::to_string(dependent.size() - shown) + " more";
  }
  const std::string directions =
      DescribeNullDirections(reduced, dependent, expand);
  return Status(
      StatusCode::kUnidentifiable,
      "the observations do not determine " + names +
          " beyond the model's declared gauge" +
          (directions.empty() ? std::string() : " (" + directions + ")") +
          ". Typical causes: a device seen by a single "
          "partner, a network that splits into groups linked by one pair, "
          "or a two-coloured (bipartite) network, where devices of one "
          "group only ever pair with devices of the other (an even ring, "
          "two rows facing each other). Add observations of these devices "
          "(a pair within one group), hold one of the parameters named at "
          "a known value, or give it a prior.",
      devices);
}

LeastSquaresOptions StageSolver::SolveOptions() const {
  LeastSquaresOptions o;
  o.solver = force_direct_ ? LinearSolver::kDirect : options_.solver;
  o.iterative_tolerance = options_.solver_tolerance;
  return o;
}

Result<StageOutcome> StageSolver::Solve(const Stage& stage) {
  BuildMapping(stage);
  BuildRows(stage);
  const int32_t n = mapping_.num_unknowns();
  norm_ = ColumnNorms(system_);
  removal_.assign(n, Removal::kNone);
  for (int32_t u = 0; u < n; ++u) {
    if (!(norm_[u] > 0)) removal_[u] = Removal::kUnidentified;
  }
  AnalyseLocalIdentifiability();
  StageOutcome outcome;
  if (Status s = ApplyGauge(&outcome.gauge); !s.ok()) return s;
  NoteRolesNeverPlayed(stage);

  // Solve; a rank deficiency beyond the gauge and the holds (a weak corner)
  // takes the dependent columns out and solves once more (weak_parts.cc).
  invisible_.assign(n, 0);
  std::vector<WeakPart> weak_parts;
  std::vector<int32_t> compact, expand;
  SparseRows reduced;
  const bool want_uncertainty = options_.uncertainty != UncertaintyMode::kOff;
  std::vector<int32_t> device_block;
  CovarianceRequest request;
  LeastSquaresOptions solve_options;
  Result<LeastSquaresSolution> solved = LeastSquaresSolution();
  std::vector<double> robust;
  std::string corner_found_by;  // set when the rank check forces direct
  int irls_iterations = 0;
  bool irls_converged = false;
  double robust_scale = 0;
  for (int attempt = 0;; ++attempt) {
    ReduceRows(&compact, &expand, &reduced);
    request = want_uncertainty ? UncertaintyRequest(compact, &device_block)
                               : CovarianceRequest();
    solve_options = SolveOptions();
    const std::vector<int64_t> column_rank = RememberedOrder(stage, expand);
    if (!column_rank.empty()) solve_options.column_rank = &column_rank;
    const bool robust_loss = options_.loss != Loss::kSquared;
    if (want_uncertainty && !robust_loss) solve_options.covariance = &request;
    // The reweighted solves change only the weights: one analysis serves
    // them all.
    SymbolicReuse reweighted;
    LeastSquaresOptions reweighted_options = solve_options;
    reweighted_options.symbolic_reuse = &reweighted;
    solved = SolveSparseLeastSquares(
        reduced, robust_loss ? reweighted_options : solve_options);
    if (solved.ok()) RememberOrder(stage, expand, solved->elimination_order);
    if (!solved.ok() && !corner_found_by.empty()) {
      return CornerNeedsDirect(corner_found_by, solved.status());
    }
    if (!solved.ok()) return solved.status();
    // Robust loss: iteratively reweighted least squares on the same system.
    robust.assign(reduced.num_rows, 1.0);
    irls_iterations = 0;
    irls_converged = false;
    robust_scale = 0;
    if (options_.loss != Loss::kSquared && solved->dependent.empty()) {
      const std::vector<double> prior = reduced.weight;
      const int width = reduced.width;
      std::vector<double> residual(reduced.num_rows);
      auto residuals = [&](const std::vector<double>& x) {
        for (int64_t r = 0; r < reduced.num_rows; ++r) {
          double v = -reduced.rhs[r];
          for (int k = 0; k < width; ++k) {
            const int32_t c = reduced.column[r * width + k];
            if (c >= 0) v += reduced.value[r * width + k] * x[c];
          }
          residual[r] = v;
        }
      };
      for (int it = 0; it < options_.max_irls_iterations; ++it) {
        residuals(solved->x);
        // Priors are not reweighted and do not enter the robust scale.
        robust_scale = RobustScale(std::vector<double>(
            residual.begin(), residual.begin() + observation_rows_));
        if (!(robust_scale > 0)) break;
        // Non-convex losses start from a few Huber iterations.
        const bool warmup = options_.loss == Loss::kTukey && it < 3;
        const Loss loss = warmup ? Loss::kHuber : options_.loss;
        const double tuning = (warmup || options_.loss_tuning <= 0)
                                  ? DefaultTuning(loss)
                                  : options_.loss_tuning;
        reduced.weight.assign(reduced.num_rows, 1.0);
        for (int64_t r = 0; r < reduced.num_rows; ++r) {
          robust[r] =
              r < observation_rows_
                  ? RobustWeight(loss, residual[r] / robust_scale, tuning)
                  : 1.0;
          // A zero weight would empty columns; a tiny one keeps them defined
          // and lets the pivot check report what the data no longer support.
          reduced.weight[r] =
              std::max(robust[r], 1e-12) * (prior.empty() ? 1.0 : prior[r]);
        }
        Result<LeastSquaresSolution> next =
            SolveSparseLeastSquares(reduced, reweighted_options);
        if (!next.ok()) return next.status();
        ++irls_iterations;
        // The step and the solution measured by what they do to the
        // predictions (each unknown times its column's norm), so the test
        // does not depend on the units of the data.
        double change = 0, size = 0;
        if (next->dependent.empty()) {
          for (size_t j = 0; j < next->x.size(); ++j) {
            const double scale = norm_[expand[j]];
            change =
                std::max(change, std::abs(next->x[j] - solved->x[j]) * scale);
            size = std::max(size, std::abs(solved->x[j]) * scale);
          }
        }
        solved = std::move(next);
        if (!solved->dependent.empty()) break;
        if (!warmup && change <= 1e-10 * size) {
          irls_converged = true;
          break;
        }
      }
      reweighted.Release();  // before the covariance's own factor
      if (want_uncertainty && solved->dependent.empty()) {
        // The covariance at the final weights (one more solve).
        solve_options.covariance = &request;
        Result<LeastSquaresSolution> last =
            SolveSparseLeastSquares(reduced, solve_options);
        if (!last.ok()) return last.status();
        solved = std::move(last);
      }
      if (!irls_converged && solved->dependent.empty() && robust_scale > 0) {
        notes_.push_back(std::string("robust loss ") + ToString(options_.loss) +
                         ": the reweighting did not settle within " +
                         std::to_string(options_.max_irls_iterations) +
                         " iterations; the last iterate is reported");
      }
    }
    reweighted.Release();  // the weak-part solves make factors of their own
    if (solved->dependent.empty()) break;
    if (solved->iterations > 0 && !force_direct_) {
      // The iterative solver's rank check found a weak corner: isolating
      // and describing it takes the direct solver's pivots (weak_parts.cc),
      // so the stage is solved again with it.
      force_direct_ = true;
      corner_found_by = RankCheckFinding(solved->dependent, expand);
      notes_.push_back(corner_found_by +
                       "; the stage was solved again with the direct solver "
                       "to isolate them");
      --attempt;
      continue;
    }
    if (options_.strict || attempt > 0) {
      return UnidentifiableError(reduced, solved->dependent, expand);
    }
    if (Status s =
            FindWeakParts(reduced, solved->dependent, expand, &weak_parts);
        !s.ok()) {
      return s;
    }
    DropInvisibleFromConditions();
  }
  for (size_t j = 0; j < expand.size(); ++j) {
    // A weak corner's unknowns keep their values (no estimate) and are
    // reported unidentified below.
    if (invisible_[expand[j]]) continue;
    SetValue(expand[j], solved->x[j], ParameterStatus::kEstimated);
  }
  for (int32_t u = 0; u < n; ++u) {
    if (invisible_[u]) removal_[u] = Removal::kUnidentified;
  }
  for (ComponentGauge& g : outcome.gauge) {
    for (int32_t u : component_unknowns_[g.component]) {
      ++g.unknowns;
      g.rank += removal_[u] == Removal::kNone;
      g.held += removal_[u] == Removal::kHeld;
      g.unidentified += removal_[u] == Removal::kUnidentified;
    }
  }
  int64_t unreached = 0;
  std::string unreached_names;
  for (int32_t u = 0; u < n; ++u) {
    switch (removal_[u]) {
      case Removal::kNone:
        break;
      case Removal::kUnidentified:
        if (stage.unreached_keep_default) {
          if (++unreached <= 5) {
            unreached_names += (unreached > 1 ? ", " : "") + UnknownName(u);
          }
        } else {
          SetValue(u, CurrentValue(u), ParameterStatus::kUnidentified);
        }
        break;
      case Removal::kHeld:
        SetValue(u, CurrentValue(u), ParameterStatus::kHeld);
        break;
      case Removal::kPinned:
        SetValue(u, CurrentValue(u), ParameterStatus::kGaugeFixed);
        break;
    }
  }
  if (unreached > 0) {
    notes_.push_back(stage.description + ": " + std::to_string(unreached) +
                     " parameter(s) appear in none of this stage's "
                     "observations and stay uncalibrated (default): " +
                     unreached_names + (unreached > 5 ? ", ..." : ""));
  }
  if (options_.gauge == GaugePolicy::kSumToZero) {
    // Per component: the shift along its directions that makes the
    // deviation from the defaults, projected on each direction, zero.
    std::vector<double> dense(n, 0.0);  // scratch, zero between uses
    for (size_t c = 0; c < component_directions_.size(); ++c) {
      const auto& dirs = component_directions_[c];
      const auto& conds = component_conditions_[c];
      if (dirs.empty()) continue;
      const int k = static_cast<int>(dirs.size());
      Eigen::MatrixXd gram(k, k);  // G = BᵀV
      Eigen::VectorXd rhs(k);      // Bᵀ(x − x₀)
      for (int a = 0; a < k; ++a) {
        rhs(a) = 0;
        for (const auto& [u, b] : conds[a]) {
          rhs(a) += b * (CurrentValue(u) - DefaultValue(u));
        }
      }
      for (int b = 0; b < k; ++b) {
        for (const auto& [u, x] : dirs[b]) dense[u] = x;
        for (int a = 0; a < k; ++a) gram(a, b) = Dot(conds[a], dense);
        for (const auto& [u, x] : dirs[b]) dense[u] = 0.0;
      }
      const Eigen::VectorXd shift =
          gram.completeOrthogonalDecomposition().solve(rhs);
      for (int a = 0; a < k; ++a) {
        for (const auto& [u, x] : dirs[a]) {
          if (removal_[u] == Removal::kHeld ||
              removal_[u] == Removal::kUnidentified) {
            continue;
          }
          SetValue(u, CurrentValue(u) - shift(a) * x,
                   ParameterStatus::kEstimated);
        }
      }
    }
    // [scale-gauge] The model maps each component to its canonical point
    // of the gauge orbit; the pinned value is then an estimate like any.
    // Where the user holds values or gives priors the map would move them:
    // the scale stays pinned at the reference device, and a note says so.
    std::vector<std::string> kept_pin(outcome.gauge.size());
    for (const ScalePin& pin : scale_pins_) {
      if (!pin.normalize) {
        for (size_t g = 0; g < outcome.gauge.size(); ++g) {
          if (outcome.gauge[g].component == pin.component) {
            kept_pin[g] = UnknownName(pin.unknown) + " = " +
                          FormatSignificant(CurrentValue(pin.unknown), 6);
            notes_.push_back(
                "component " + std::to_string(pin.component) +
                ": the scale gauge stays at the reference device (" +
                kept_pin[g] +
                "): its sum-to-zero normalisation would move the values "
                "held or given a prior there");
          }
        }
        continue;
      }
      SetValue(pin.unknown, CurrentValue(pin.unknown),
               ParameterStatus::kEstimated);
      MapToCanonicalGauge(pin, &values_);
    }
    for (size_t g = 0; g < outcome.gauge.size(); ++g) {
      ComponentGauge& cg = outcome.gauge[g];
      cg.pinned.clear();
      if (kept_pin[g].empty()) {
        cg.reference.clear();
      } else {
        cg.pinned.push_back(kept_pin[g]);
      }
    }
  }
  FitStatistics& st = outcome.statistics;
  st.observations = system_.num_rows;
  st.priors = system_.num_rows - observation_rows_;
  // Unknowns solved for (a weak corner's count: its rows are fitted by them).
  st.unknowns = static_cast<int64_t>(expand.size());
  st.gauge_constraints = 0;
  for (const auto& dirs : component_directions_) {
    st.gauge_constraints += static_cast<int64_t>(dirs.size());
  }
  st.gauge_constraints += static_cast<int64_t>(scale_pins_.size());
  st.degrees_of_freedom = st.observations - st.unknowns;
  st.weighted_rss = solved->weighted_rss;
  st.chi2 = solved->weighted_rss;
  st.reduced_chi2 = st.degrees_of_freedom > 0
                        ? st.chi2 / static_cast<double>(st.degrees_of_freedom)
                        : 0.0;
  st.irls_iterations = irls_iterations;
  if (irls_iterations > 0) {
    st.termination =
        irls_converged ? Termination::kConverged : Termination::kIterationLimit;
  }
  st.robust_scale = robust_scale;
  outcome.robust_weight.assign(obs_.size(),
                               std::numeric_limits<double>::quiet_NaN());
  for (int64_t r = 0; r < observation_rows_; ++r) {
    outcome.robust_weight[row_of_[r]] = robust[r];
    st.downweighted += robust[r] < 0.5;
  }
  double weight_sum = 0;
  for (int64_t r = 0; r < reduced.num_rows; ++r) {
    weight_sum += reduced.weight.empty() ? 1.0 : reduced.weight[r];
  }
  st.rms_residual =
      weight_sum > 0 ? std::sqrt(st.weighted_rss / weight_sum) : 0;
  st.backend = solved->backend;
  st.factor_nonzeros = solved->factor_nonzeros;
  st.backend_reason = solved->backend_reason;
  st.solver_iterations = solved->iterations;
  st.relative_gradient = solved->relative_gradient;
  st.analyse_seconds = solved->analyse_seconds;
  st.factor_seconds = solved->factor_seconds;
  st.solve_seconds = solved->solve_seconds;
  if (want_uncertainty) {
    StoreUncertainty(solved->covariance, request, device_block, compact, st);
  }
  // Report components by their number in the whole observation graph. A
  // masked (role-wise) stage sees only part of it and shared unknowns join
  // components; otherwise the stage's numbering is already the whole graph's.
  bool renumber = !stage.mask.empty();
  for (int32_t u = 0; u < n && !renumber; ++u) renumber = mapping_.owner(u) < 0;
  for (WeakPart& part : weak_parts) {
    part.public_part.component = part.stage_component;
  }
  if (renumber) {
    const ObservationGraph whole(obs_);
    for (ComponentGauge& g : outcome.gauge) {
      g.component = whole.component()[component_first_device_[g.component]];
    }
    for (WeakPart& part : weak_parts) {
      if (part.devices.empty()) continue;
      part.public_part.component = whole.component()[part.devices.front()];
    }
  }
  for (WeakPart& part : weak_parts) {
    outcome.unidentified_parts.push_back(std::move(part.public_part));
  }
  return outcome;
}

}  // namespace macrocal::calibration_internal
