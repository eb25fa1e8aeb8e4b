// Which device roles are faulty, after the exclusion rounds of
// DetectFaults (faults.h, docs/faults.md "Devices and kinds"): a role is
// flagged when its test rejects on the final fit; or when its final-fit
// readings and its excluded readings (their w when excluded) together
// reject, and still do without its worst excluded reading; or when at least
// `min_readings_for_device` of its readings were excluded. Šidák over the
// roles tested. Against swamping, in order of their first test each
// flagged role takes its readings out of the later roles' tests.
#ifndef MACROCAL_CORE_SRC_FAULTS_FLAG_DEVICES_H_
#define MACROCAL_CORE_SRC_FAULTS_FLAG_DEVICES_H_

#include <cstdint>
#include <vector>

#include "faults/fault_rounds.h"
#include "faults/fault_statistics.h"
#include "macrocal/faults.h"

namespace macrocal::faults_internal {

struct FinalRound {
  const ModelInstance& model;
  const Dataset& data;
  const std::vector<DeviceRole>& roles;
  const std::vector<double>& raw;     // every reading's raw value
  const std::vector<double>& times;   // its time; empty: none
  const std::vector<uint8_t>& stuck;  // per device
  const RoundResiduals& round;        // the final fit
  const RoundTests& tests;            // its tests
  const std::vector<uint8_t>& excluded;
  const std::vector<uint8_t>& by_event;  // excluded with its event
  const std::vector<ReadingTest>& at_exclusion;
};

// The flagged roles, in the order they were flagged (effect_unit unset).
std::vector<DeviceTest> FlagDevices(const FinalRound& final_round,
                                    const FaultOptions& options);

}  // namespace macrocal::faults_internal

#endif  // MACROCAL_CORE_SRC_FAULTS_FLAG_DEVICES_H_
