// Calibrate: choose every device's parameters from the observations with one
// of the paper's methods (Whitehouse & Culler 2002, §7), generic over models.
//
//   none       every device keeps its uncalibrated default
//   uniform    one value per parameter for all devices (a single regression)
//   iterative  a reference device of role 0 calibrates every role-1 device,
//              then a reference role-1 device calibrates every role-0 device
//   mean       every role-1 device against all role-0 devices left at defaults
//   joint      all parameters of all devices at once, sparse least squares
//
// Gauge. Joint problems cannot see the model's declared gauge directions
// (e.g. tx_bias + c, rx_bias − c). Each connected component gets an explicit
// gauge, reported in the result: `reference` pins the declared directions at
// one device (default: the device with the most observations) to its current
// values, the paper's convention; `sum-to-zero` shifts along the directions
// so that the deviation from the defaults, projected on each direction, sums
// to zero over the component (transmitters and receivers share the common
// terms equally). Predictions do not depend on the choice.
//
// Robust fits. With a robust loss every stage is solved by iteratively
// reweighted least squares; the residual and final weight of every
// observation are in the result.
//
// Nonlinear models (Model::nonlinear). Every stage is solved by Gauss–Newton:
// linearise at the current values, solve the stage's linear problem (with
// its gauge, holds and IRLS) for the new values, and accept the step if the
// weighted sum of squared residuals of the nonlinear model, χ², does not
// grow; otherwise halve it (up to 30 times). Converged when a step changes
// χ² by less than 1e-10 relative or no parameter by more than 1e-9·(1 + |θ|);
// the iteration count and the criterion met are in the statistics and the
// stage description. The joint method starts from Model::InitialValues (from
// the defaults, with a note, when the linearisation there is rank-deficient
// beyond the declared gauge); a later iterate where it is stops the
// iteration at the last accepted values, with a note.
//
// Identifiability. A parameter no observation touches is reported
// unidentified and gets no value. A device whose own parameters the data
// cannot separate (a receiver that hears a single distance: only bias +
// d·gain is seen) has the later-declared parameter held at its default, with
// a note saying which combination is determined. Any further rank deficiency
// (a weak corner: two devices hanging off the network by one link) does not
// stop the fit: the parameters that the invisible directions move are
// reported unidentified (no value) and named in
// CalibrationResult::unidentified_parts and a note; every other parameter
// gets the value it has in any least-squares solution (unique: removing the
// dependent columns and solving gives it). CalibrationOptions::strict
// returns kUnidentifiable naming the parameters instead. A nonlinear model
// is iterated strictly first (a singular linearisation stops or restarts
// the iteration as above); only when that fails is it iterated again with
// weak corners allowed.
//
// Plausibility. A model may declare a plausible range per parameter
// (ParameterSpec::plausible_min/max); estimated values outside it, and
// values whose σ exceeds their distance to the range's bound, are counted
// in CalibrationResult::implausible with a note each (plausibility.h).
#ifndef MACROCAL_CALIBRATION_H_
#define MACROCAL_CALIBRATION_H_

#include <limits>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "macrocal/model.h"
#include "macrocal/observations.h"
#include "macrocal/parameter_values.h"
#include "macrocal/progress.h"
#include "macrocal/robust_loss.h"
#include "macrocal/sparse_least_squares.h"
#include "macrocal/status.h"

namespace macrocal {

// kReference is the chained reference method of event models (event_fit.h);
// the others are the paper's methods for pair models (above).
// kAuto: auto-calibration without known distances (paper §9), for models
// whose predictions are distances (Model::metric_predictions): the
// consistency of the two directions of every pair, the triangle inequality
// on every triangle of observed pairs, and a pull of each parameter toward
// its default (docs/auto-calibration.md).
enum class Method {
  kNone,
  kUniform,
  kIterative,
  kMean,
  kJoint,
  kReference,
  kAuto
};
const char* ToString(Method method);
Result<Method> ParseMethod(std::string_view name);
std::vector<Method> AllMethods();

enum class GaugePolicy { kReference, kSumToZero };

// Standard errors and covariances: kAuto computes them unless the Cholesky
// factor is very large (then a note says so), kOn always, kOff never.
enum class UncertaintyMode { kAuto, kOn, kOff };
const char* ToString(UncertaintyMode mode);
Result<UncertaintyMode> ParseUncertaintyMode(std::string_view name);
const char* ToString(GaugePolicy policy);
Result<GaugePolicy> ParseGaugePolicy(std::string_view name);

// A parameter held at a known value: `device` empty means every device,
// `parameter` empty every parameter of the device; value NaN holds it at its
// default. Anchors (devices whose parameters are known) are holds with the
// known values.
struct HeldParameter {
  std::string device;
  std::string parameter;
  double value = std::numeric_limits<double>::quiet_NaN();
};

// A Gaussian prior on a parameter, parameter ~ N(mean, sigma²), added to the
// fit as one more observation with weight 1/sigma² (same device/parameter
// conventions as HeldParameter). A prior fixes the gauge directions that move
// the parameter: those are reported as determined by priors.
struct ParameterPrior {
  std::string device;
  std::string parameter;
  double mean = 0;
  double sigma = 1;
};

// The orders in which the direct solver eliminated each stage's parameters,
// remembered across fits of one network (compare fits every fold of it): a
// fit given one records, per stage, the order its first solve used, and a
// later fit eliminates the same parameters in that order instead of
// computing an ordering again (METIS). Only the speed depends on it.
struct EliminationOrders {
  // Stage description -> rank per (device · slots + slot), −1 where the
  // stage had no such unknown.
  std::map<std::string, std::vector<int64_t>> rank;
};

struct CalibrationOptions {
  Method method = Method::kJoint;
  GaugePolicy gauge = GaugePolicy::kSumToZero;
  // Device id used as the gauge reference and as the iterative method's
  // role-0 reference (empty: the device with the most observations).
  std::string reference;
  // The iterative method's role-1 reference (empty: the most observed
  // device that the role-0 reference reaches).
  std::string reference_receiver;
  // Robust estimation by IRLS (robust_loss.h); squared = plain least squares.
  Loss loss = Loss::kSquared;
  double loss_tuning = 0;  // 0: the loss's default constant
  int max_irls_iterations = 50;
  UncertaintyMode uncertainty = UncertaintyMode::kAuto;
  // True: the weights are inverse variances and the covariance is the
  // cofactor (AᵀWA)⁻¹ itself (a priori). False (default): it is scaled by
  // χ²/dof, the noise level the residuals show (a posteriori).
  bool weights_are_inverse_variances = false;
  std::vector<HeldParameter> hold;
  std::vector<ParameterPrior> priors;
  int max_nonlinear_iterations = 100;  // Gauss–Newton, nonlinear models
  // The linear solver of every least-squares solve (sparse_least_squares.h):
  // auto picks the direct one below LeastSquaresOptions'
  // iterative_min_columns unknowns and AMG-PCG above; the tolerance is the
  // iterative solver's relative residual.
  LinearSolver solver = LinearSolver::kAuto;
  double solver_tolerance = 1e-10;
  // True: a rank deficiency beyond the declared gauge and the per-device
  // holds is an error (kUnidentifiable) instead of unidentified parts.
  bool strict = false;
  // Told of the stages ("assembling", "solving" with the fraction of the
  // method's stages done, "finishing"); may be null. Solvers may report
  // finer fractions of "solving" through it.
  ProgressSink* progress = nullptr;
  // Non-null: orders to reuse, and to record (see EliminationOrders).
  EliminationOrders* elimination_orders = nullptr;

  // kInvalidArgument naming the first option that cannot be used: a tuning
  // constant that is not a finite number ≥ 0, iteration limits below 1, a
  // held value or prior mean beyond ±kMaxObservationMagnitude, a prior σ
  // that is not positive and finite or so small that 1/σ² overflows (such a
  // prior is a hold). Calibrate calls it before anything else.
  Status Validate() const;
};

// The uncertainty of the estimated parameters in the gauge in force:
// σ of every parameter and the covariance between the parameters of the same
// device (NaN where not available: not estimated, held, unidentified). For
// the reference gauge the pinned parameters have σ = 0; for sum-to-zero the
// covariance is that of the projected estimate. Role-wise methods
// (iterative, mean) give σ conditional on the earlier stages and the fixed
// defaults.
struct ParameterUncertainty {
  bool available = false;
  std::string scale;            // how σ² was fixed, e.g. "χ²/dof = 1.3"
  std::string skipped_because;  // when not available
  int num_slots = 0;
  std::vector<double> sigma;       // device × slot
  std::vector<double> covariance;  // device × slot × slot
  double Sigma(int32_t device, int slot) const {
    return sigma[static_cast<size_t>(device) * num_slots + slot];
  }
  double Covariance(int32_t device, int a, int b) const {
    return covariance[(static_cast<size_t>(device) * num_slots + a) *
                          num_slots +
                      b];
  }
  // Covariance / (σ_a σ_b); NaN when either σ is 0 or unavailable.
  double Correlation(int32_t device, int a, int b) const;
};

// What fixes the gauge of one connected component, and how much of it the
// data determine: rank = unknowns solved for; the rest are the gauge
// directions in force, parameters held because a device's own parameters
// cannot be separated, and parameters no observation touches.
struct ComponentGauge {
  int32_t component = 0;
  int32_t num_devices = 0;
  std::string reference;                // device id; empty for sum-to-zero
  std::vector<std::string> directions;  // declared directions in force
  std::vector<std::string> pinned;      // "tx_bias[n0] = 0", reference gauge
  // Declared directions that need no gauge here, and why: "[...] fixed by
  // held parameters" or "[...] fixed by priors".
  std::vector<std::string> determined;
  int64_t unknowns = 0;  // free unknowns of the component before the gauge
  int64_t rank = 0;      // unknowns the data determine (solved for)
  int64_t held = 0;      // held: inseparable within a device
  int64_t unidentified = 0;
};

// How the last stage's solve ended: one direct least-squares solve (a
// linear model with squared loss), or an iteration (robust reweighting,
// Gauss–Newton) that met its convergence test or ran out of iterations (the
// last iterate is reported, with a note).
enum class Termination { kDirect, kConverged, kIterationLimit };
const char* ToString(Termination termination);

struct FitStatistics {
  int64_t observations = 0;  // rows used by the last stage
  int64_t unknowns = 0;      // estimated unknowns
  int64_t gauge_constraints = 0;
  int64_t priors = 0;  // prior rows among the observations
  int64_t degrees_of_freedom = 0;
  double weighted_rss = 0;  // Σ w r² in target units²
  double rms_residual = 0;  // sqrt(Σ w r² / Σ w), over every observation
  // χ² = Σ w r² of the last stage with its final weights, against its
  // degrees of freedom; when the weights are inverse variances χ²/dof ≈ 1
  // for a model that fits.
  double chi2 = 0;
  double reduced_chi2 = 0;
  double robust_scale = 0;   // MAD/0.6745 of the residuals (robust fits)
  int irls_iterations = 0;   // 0 for plain least squares
  int64_t downweighted = 0;  // observations with robust weight < 0.5
  // Nonlinear models: Gauss–Newton iterations (linear solves) of the last
  // stage, step halvings in all, and whether a convergence test was met.
  int nonlinear_iterations = 0;
  int step_halvings = 0;
  bool nonlinear_converged = false;
  Termination termination = Termination::kDirect;
  // The linear solver and ordering of the last solve, e.g. "CHOLMOD
  // supernodal LLt, ordering AMD", and the size of its Cholesky factor: the
  // same for the same input. The timings differ run to run: reports that
  // must be byte-identical (parameter files) leave them out.
  std::string backend;
  std::string backend_reason;  // why this solver
  double factor_nonzeros = 0;
  // The iterative solver: iterations and the achieved optimality
  // ‖Aᵀ W r‖ / ‖Aᵀ W b‖ (0 for the direct solver).
  int solver_iterations = 0;
  double relative_gradient = 0;
  double analyse_seconds = 0;  // fill-reducing ordering, symbolic analysis
  double factor_seconds = 0;   // numeric factorisation
  double solve_seconds = 0;    // triangular solves and refinement
};

// A part of the network the observations cannot determine beyond the
// declared gauge (a weak corner): the devices and parameters that the
// invisible directions move, the directions themselves (in parameter terms,
// "changing a by 1, b by -2 together leaves every prediction unchanged"; the
// first few), and the observations touching these devices against their
// unknowns (the missing observations). Its parameters are unidentified.
struct UnidentifiedPart {
  int32_t component = 0;                // as in ComponentGauge
  std::vector<std::string> devices;     // device ids, registry order
  std::vector<std::string> parameters;  // "tx_gain[n5]", registry order
  std::vector<std::string> directions;  // described invisible directions
  int64_t invisible_directions = 0;     // how many there are in all
  int64_t observations = 0;             // rows with a device of the part
  int64_t unknowns = 0;  // unknowns of its devices the stage solved for
};

// Estimated values of one parameter that look physically wrong against the
// range the model declares (ParameterSpec::plausible_min/max): kind
// "outside" (the value lies outside the range) or "uncertain" (σ exceeds
// the distance from the value to the range's bound, so the data do not
// tell which side it is on). `devices`: the worst (at most 5; furthest
// outside, or largest σ over distance), `worst`: their values.
struct ImplausibleValues {
  std::string kind;
  std::string parameter;
  std::string range;  // e.g. "> 0"
  int64_t count = 0;
  int64_t estimated = 0;  // estimated values of the parameter in all
  std::vector<std::string> devices;
  std::vector<double> worst;
  double suggested_mean = 0;  // the parameter's default, for a prior
};

struct CalibrationResult {
  Method method = Method::kJoint;
  GaugePolicy gauge_policy = GaugePolicy::kSumToZero;
  Loss loss = Loss::kSquared;
  ParameterValues values;
  std::vector<ComponentGauge> gauge;
  FitStatistics statistics;
  std::vector<std::string> stages;  // what each stage did
  std::vector<std::string> notes;   // held / unidentified parameters
  // Per observation (input order) of the last stage: residual = prediction −
  // target in target units, and the robust weight (1 for squared loss); NaN
  // for observations that stage did not use.
  std::vector<double> residual;
  std::vector<double> robust_weight;
  ParameterUncertainty uncertainty;
  std::vector<UnidentifiedPart> unidentified_parts;
  std::vector<ImplausibleValues> implausible;
};

Result<CalibrationResult> Calibrate(const Model& model,
                                    const PairObservations& observations,
                                    const CalibrationOptions& options);

// The uncalibrated parameter values of the model for these devices.
ParameterValues DefaultValues(const Model& model, int32_t num_devices);

}  // namespace macrocal

#endif  // MACROCAL_CALIBRATION_H_
