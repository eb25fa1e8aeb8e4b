// The rounds of fault detection (internal to core/src/faults): one fit on
// the observations not excluded, spread back over the dataset, and what the
// tests need of the data (device roles, raw readings, stuck devices, the
// record of one reading).
#ifndef MACROCAL_CORE_SRC_FAULTS_FAULT_ROUNDS_H_
#define MACROCAL_CORE_SRC_FAULTS_FAULT_ROUNDS_H_

#include <cstdint>
#include <string>
#include <vector>

#include "faults/fault_statistics.h"
#include "macrocal/calibration.h"
#include "macrocal/dataset.h"
#include "macrocal/faults.h"
#include "macrocal/model_instance.h"

namespace macrocal::faults_internal {

// The fit of one round on the observations not excluded: residuals,
// weights and leverages by dataset index, and every observation's residual
// at the round's parameters (`predicted`, excluded ones included).
Result<RoundResiduals> FitRound(const ModelInstance& model, const Dataset& data,
                                const std::vector<uint8_t>& excluded,
                                const CalibrationOptions& options);

// Every device in every role it plays.
std::vector<DeviceRole> DeviceRoles(const Dataset& data);

// The raw reading of every observation.
std::vector<double> RawValues(const Dataset& data);

// Event models: devices whose readings never change while the events they
// saw are read differently by others.
std::vector<uint8_t> StuckDevices(const Dataset& data);

// The model's name of a role ("transmitter", "sensor").
std::string RoleName(const ModelInstance& model, int role);

// The record of observation i in a round.
ReadingTest MakeReadingTest(const Dataset& data, int64_t i,
                            const RoundResiduals& round,
                            const RoundTests& tests);

}  // namespace macrocal::faults_internal

#endif  // MACROCAL_CORE_SRC_FAULTS_FAULT_ROUNDS_H_
