// The rounds of fault detection (internal to core/src/faults): one fit on
// the observations not excluded, spread back over the dataset, and what the
// tests need of the data (residuals at given parameters, device roles, raw
// readings, stuck devices, the record of one reading).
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

// Residuals (prediction − target, model units) of every pair observation at
// `values`; NaN where a parameter it needs is not usable.
std::vector<double> PredictedPairResiduals(const Model& model,
                                           const PairObservations& obs,
                                           const ParameterValues& values);
// Every reading's calibrated value at `values` minus its event's estimated
// stimulus (the weighted mean of the calibrated readings of the event that
// `keep` keeps); NaN where the reading has no calibrated value.
std::vector<double> PredictedReadingResiduals(const EventModel& model,
                                              const EventObservations& obs,
                                              const std::vector<uint8_t>& keep,
                                              const ParameterValues& values);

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
