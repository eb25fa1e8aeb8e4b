// Flags of `fit` that constrain or qualify the estimate: holds, anchors,
// priors, the uncertainty mode and the linear solver (docs/cli.md,
// docs/uncertainty.md, docs/performance.md).
//
//   --hold DEVICE[:PARAMETER][=VALUE]   hold at VALUE (default: the default)
//                                       DEVICE '*' = every device
//   --hold-file FILE                    CSV device,parameter[,value]
//   --anchors FILE.json                 a parameter file from `fit`: every
//                                       device of it in the observations is
//                                       held at its values
//   --prior DEVICE:PARAMETER=MEAN,SIGMA Gaussian prior ('*' = every device)
//   --prior-file FILE                   CSV device,parameter,mean,sigma
#ifndef MACROCAL_APPS_CONSTRAINT_FLAGS_H_
#define MACROCAL_APPS_CONSTRAINT_FLAGS_H_

#include <CLI/CLI.hpp>
#include <string>
#include <vector>

#include "macrocal/calibration.h"
#include "macrocal/constraints.h"
#include "macrocal/status.h"

namespace macrocal::cli {

struct ConstraintFlags {
  ConstraintSources sources;
  std::string uncertainty = "auto";
  bool sigma_from_weights = false;
  std::string solver = "auto";
  double solver_tolerance = 1e-10;

  // `estimates`: also the flags of estimation only (priors, the
  // uncertainty mode); fault detection takes neither.
  void Add(CLI::App* app, bool estimates = true);
  void AddEstimateFlags(CLI::App* app);
  // The uncertainty and solver settings into `options`.
  Status Apply(CalibrationOptions* options) const;
};

}  // namespace macrocal::cli

#endif  // MACROCAL_APPS_CONSTRAINT_FLAGS_H_
