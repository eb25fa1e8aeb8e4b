// Holds, priors and anchors from files (docs/uncertainty.md).
//
//   hold table   CSV device,parameter[,value]: hold the parameter at the
//                value (an empty value or no value column: its default)
//   prior table  CSV device,parameter,mean,sigma: a Gaussian prior
//   anchors      a parameter file from `fit`: every device of it that is in
//                the observations is held at its values
//
// In both tables device '*' means every device and an empty parameter (hold
// table only) every parameter of the device. Devices must be in the
// observations and parameters in the model; every problem names
// file:line:column. Both tables go through one reader.
#ifndef MACROCAL_CONSTRAINT_FILES_H_
#define MACROCAL_CONSTRAINT_FILES_H_

#include <string>
#include <vector>

#include "macrocal/calibration.h"
#include "macrocal/csv_table.h"
#include "macrocal/device_registry.h"
#include "macrocal/model.h"
#include "macrocal/parameter_file.h"
#include "macrocal/status.h"

namespace macrocal {

Result<std::vector<HeldParameter>> ReadHoldTable(const CsvTable& table,
                                                 const Model& model,
                                                 const DeviceRegistry& devices);
Result<std::vector<ParameterPrior>> ReadPriorTable(
    const CsvTable& table, const Model& model, const DeviceRegistry& devices);

// The holds an anchor file makes (`name` stands for the file in messages).
// Refused when its parameters differ from the model's, when it was fitted
// under other model options (another unit: its values would be held as they
// are), or when none of its devices is in the observations.
Result<std::vector<HeldParameter>> AnchorHolds(const ParameterFile& file,
                                               const std::string& name,
                                               const Model& model,
                                               const DeviceRegistry& devices);

}  // namespace macrocal

#endif  // MACROCAL_CONSTRAINT_FILES_H_
