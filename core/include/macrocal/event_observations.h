// EventObservations: readings of shared stimuli, one row per reading.
//
// An event is one stimulus seen by several devices: a radio broadcast heard
// by receivers (each reading is the local time its clock gave the event), or
// one instant of a temperature seen by co-located sensors (each reading is a
// sensor's raw value). Readings of the same event saw the same true value,
// which is not known (`truth` gives it when it is, for evaluation only).
//
// Readings are exact decimals (exact_number.h), so 19-digit nanosecond
// timestamps keep every digit; `weight` is the relative weight of a reading
// (an inverse variance, 1 by default). `order`, when the input has an order
// column (a time of day, a sequence number), sorts the events for blocked
// cross-validation and for fault kinds that need time (steps, drift); it is
// empty otherwise.
#ifndef MACROCAL_EVENT_OBSERVATIONS_H_
#define MACROCAL_EVENT_OBSERVATIONS_H_

#include <cstdint>
#include <string>
#include <vector>

#include "macrocal/device_registry.h"
#include "macrocal/exact_number.h"

namespace macrocal {

struct EventObservations {
  DeviceRegistry devices;
  std::vector<std::string> event_ids;  // first-seen order
  // One entry per reading, in input order.
  std::vector<int32_t> event;
  std::vector<int32_t> device;
  std::vector<ExactNumber> value;  // the raw reading
  std::vector<ExactNumber> truth;  // the event's true value, or empty
  std::vector<double> weight;      // empty when every weight is 1
  std::vector<double> order;       // empty when there is no order column
  // What the reader subtracted from each reading (a clock's propagation
  // delay, as a double), for plausibility checks; empty when nothing was.
  std::vector<double> correction;
  std::vector<int64_t> input_row;  // row of the input table, for messages

  int64_t size() const { return static_cast<int64_t>(event.size()); }
  int32_t num_events() const { return static_cast<int32_t>(event_ids.size()); }
  bool has_truth() const { return !truth.empty(); }
  double weight_of(int64_t i) const { return weight.empty() ? 1.0 : weight[i]; }
  // The readings of every event, in input order.
  std::vector<std::vector<int64_t>> ByEvent() const;
  // The readings with mask[i] != 0; devices and event ids (and so every
  // index) unchanged.
  EventObservations Subset(const std::vector<uint8_t>& mask) const;
  // The readings of the events with event_mask[e] != 0; devices and event
  // ids (and so every index) unchanged.
  EventObservations SubsetOfEvents(
      const std::vector<uint8_t>& event_mask) const;
};

}  // namespace macrocal

#endif  // MACROCAL_EVENT_OBSERVATIONS_H_
