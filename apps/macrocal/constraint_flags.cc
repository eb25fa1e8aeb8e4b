#include "constraint_flags.h"

namespace macrocal::cli {

void ConstraintFlags::Add(CLI::App* app, bool estimates) {
  app->add_option("--hold", sources.hold_specs,
                  "hold DEVICE[:PARAMETER][=VALUE] fixed (DEVICE '*' = all "
                  "devices; default value: the parameter's default); "
                  "repeatable")
      ->allow_extra_args(false)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  app->add_option("--hold-file", sources.hold_file,
                  "CSV of parameters to hold: device,parameter[,value]");
  app->add_option("--anchors", sources.anchors,
                  "parameter file (JSON from fit): hold every device of it "
                  "that is in the observations at its values");
  if (estimates) AddEstimateFlags(app);
  app->add_flag(
      "--sigma-from-weights", sigma_from_weights,
      "the weights are inverse variances: do not rescale the "
      "covariance by chi2/dof (faults, fit --exclude-faults: sigma = 1 a "
      "priori)");
}

void ConstraintFlags::AddEstimateFlags(CLI::App* app) {
  app->add_option("--prior", sources.prior_specs,
                  "Gaussian prior DEVICE:PARAMETER=MEAN,SIGMA (DEVICE '*' = "
                  "all devices); repeatable")
      ->allow_extra_args(false)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  app->add_option("--prior-file", sources.prior_file,
                  "CSV of priors: device,parameter,mean,sigma");
  app->add_option("--uncertainty", uncertainty,
                  "standard errors: auto (unless the problem is very large), "
                  "on or off")
      ->capture_default_str();
  app->add_option("--solver", solver,
                  "linear solver: auto (direct sparse Cholesky below 500000 "
                  "unknowns, AMG-preconditioned conjugate gradients above), "
                  "direct or iterative")
      ->capture_default_str();
  app->add_option("--solver-tolerance", solver_tolerance,
                  "iterative solver: relative residual of the normal "
                  "equations at which it stops")
      ->capture_default_str();
}

Status ConstraintFlags::Apply(CalibrationOptions* options) const {
  Result<UncertaintyMode> mode = ParseUncertaintyMode(uncertainty);
  if (!mode.ok()) return mode.status();
  options->uncertainty = *mode;
  Result<LinearSolver> chosen = ParseLinearSolver(solver);
  if (!chosen.ok()) return chosen.status();
  options->solver = *chosen;
  options->solver_tolerance = solver_tolerance;
  options->weights_are_inverse_variances = sigma_from_weights;
  return Status::Ok();
}

}  // namespace macrocal::cli
