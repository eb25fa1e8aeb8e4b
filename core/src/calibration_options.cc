// CalibrationOptions::Validate: the options checked once, before solving.
#include <cmath>
#include <string>

#include "macrocal/calibration.h"
#include "macrocal/number_format.h"

namespace macrocal {
namespace {

std::string Target(const std::string& device, const std::string& parameter) {
  return (device.empty() ? std::string("*") : device) +
         (parameter.empty() ? std::string() : ":" + parameter);
}

}  // namespace

Status CalibrationOptions::Validate() const {
  if (!std::isfinite(loss_tuning) || loss_tuning < 0) {
    return InvalidArgument(
        "the robust loss's tuning constant must be a "
        "finite number ≥ 0 (0: the loss's default), not " +
        FormatSignificant(loss_tuning, 6));
  }
  if (max_irls_iterations < 1 || max_nonlinear_iterations < 1) {
    return InvalidArgument("iteration limits must be at least 1");
  }
  if (!(solver_tolerance > 0 && solver_tolerance < 1)) {
    return InvalidArgument(
        "the solver tolerance must be a number in (0, 1), not " +
        FormatSignificant(solver_tolerance, 6));
  }
  for (const HeldParameter& h : hold) {
    if (std::isnan(h.value)) continue;  // held at its default
    if (!(std::abs(h.value) <= kMaxObservationMagnitude)) {
      return InvalidArgument(
          "hold " + Target(h.device, h.parameter) + ": the value " +
          FormatSignificant(h.value, 6) +
          " is not a finite number within ±1e150, the range in which "
          "macrocal can square numbers without overflow");
    }
  }
  for (const ParameterPrior& p : priors) {
    const std::string what = "prior on " + Target(p.device, p.parameter);
    if (!(std::abs(p.mean) <= kMaxObservationMagnitude)) {
      return InvalidArgument(what + ": the mean " +
                             FormatSignificant(p.mean, 6) +
                             " is not a finite number within ±1e150");
    }
    if (!(p.sigma > 0) || !std::isfinite(p.sigma)) {
      return InvalidArgument(what +
                             ": sigma must be a positive finite "
                             "number, not " +
                             FormatSignificant(p.sigma, 6));
    }
    // The prior enters as one more observation of weight 1/σ².
    const double weight = 1.0 / (p.sigma * p.sigma);
    if (!std::isfinite(weight)) {
      return InvalidArgument(
          what + ": sigma " + FormatSignificant(p.sigma, 6) +
          " is so small that its weight 1/sigma² overflows; a prior that "
          "tight is a hold: hold the parameter at " +
          FormatSignificant(p.mean, 6) + " instead");
    }
    if (!(weight > 0)) {
      return InvalidArgument(what + ": sigma " + FormatSignificant(p.sigma, 6) +
                             " is so large that the prior carries no "
                             "information (1/sigma² underflows); leave it out");
    }
  }
  return Status::Ok();
}

}  // namespace macrocal
