// Flags of `fit` that constrain or qualify the estimate: holds, anchors,
// priors and the uncertainty mode (docs/cli.md, docs/gauge.md).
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
#include "macrocal/model.h"
#include "macrocal/observations.h"
#include "macrocal/status.h"

namespace macrocal::cli {

struct ConstraintFlags {
  std::vector<std::string> hold;
  std::string hold_file;
  std::string anchors;
  std::vector<std::string> prior;
  std::string prior_file;
  std::string uncertainty = "auto";
  bool sigma_from_weights = false;

  void Add(CLI::App* app);
  // Fills the options' holds, priors and uncertainty settings.
  Status Apply(const Model& model, const PairObservations& observations,
               CalibrationOptions* options) const;
};

// "n3:tx_bias=0.2" → {device n3, parameter tx_bias, value 0.2}; exposed for
// tests.
Result<HeldParameter> ParseHold(const std::string& spec, const Model& model);
Result<ParameterPrior> ParsePrior(const std::string& spec, const Model& model);

}  // namespace macrocal::cli

#endif  // MACROCAL_APPS_CONSTRAINT_FLAGS_H_
