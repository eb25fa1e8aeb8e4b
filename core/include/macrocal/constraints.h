// Holds, priors and anchors, from text and from files, for any model
// (docs/uncertainty.md).
//
//   hold spec    DEVICE[:PARAMETER][=VALUE]: hold at VALUE (default: the
//                parameter's default); DEVICE '*' = every device, no
//                PARAMETER = every parameter of the device
//   prior spec   DEVICE:PARAMETER=MEAN,SIGMA: a Gaussian prior
//   hold table   CSV device,parameter[,value] (an empty value: the default)
//   prior table  CSV device,parameter,mean,sigma
//   anchors      a parameter file from `fit`: every device of it that is in
//                the observations is held at its values
//
// Devices must be in the observations and parameters in the model; every
// problem names the spec or file:line:column. Both tables go through one
// reader.
#ifndef MACROCAL_CONSTRAINTS_H_
#define MACROCAL_CONSTRAINTS_H_

#include <string>
#include <vector>

#include "macrocal/calibration.h"
#include "macrocal/csv_table.h"
#include "macrocal/device_registry.h"
#include "macrocal/model_instance.h"
#include "macrocal/parameter_file.h"
#include "macrocal/status.h"

namespace macrocal {

Result<HeldParameter> ParseHoldSpec(const std::string& spec,
                                    const std::vector<ParameterSpec>& params);
Result<ParameterPrior> ParsePriorSpec(const std::string& spec,
                                      const std::vector<ParameterSpec>& params);

Result<std::vector<HeldParameter>> ReadHoldTable(const CsvTable& table,
                                                 const ModelInstance& model,
                                                 const DeviceRegistry& devices);
Result<std::vector<ParameterPrior>> ReadPriorTable(
    const CsvTable& table, const ModelInstance& model,
    const DeviceRegistry& devices);

// The holds an anchor file makes (`name` stands for the file in messages).
// Refused when its parameters differ from the model's, when it was fitted
// under other model options (another unit: its values would be held as they
// are), or when none of its devices is in the observations.
Result<std::vector<HeldParameter>> AnchorHolds(const ParameterFile& file,
                                               const std::string& name,
                                               const ModelInstance& model,
                                               const DeviceRegistry& devices);

// Where a fit's holds and priors come from.
struct ConstraintSources {
  std::vector<std::string> hold_specs;
  std::string hold_file;  // "" none
  std::vector<std::string> prior_specs;
  std::string prior_file;
  std::string anchors;
};

// Every hold and prior of `sources`, appended to options->hold / priors.
Status AddConstraints(const ConstraintSources& sources,
                      const ModelInstance& model, const DeviceRegistry& devices,
                      CalibrationOptions* options);

}  // namespace macrocal

#endif  // MACROCAL_CONSTRAINTS_H_
