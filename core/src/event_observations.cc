#include "macrocal/event_observations.h"

namespace macrocal {

std::vector<std::vector<int64_t>> EventObservations::ByEvent() const {
  std::vector<std::vector<int64_t>> by(event_ids.size());
  for (int64_t i = 0; i < size(); ++i) by[event[i]].push_back(i);
  return by;
}

EventObservations EventObservations::Subset(
    const std::vector<uint8_t>& mask) const {
  EventObservations out;
  out.devices = devices;
  out.event_ids = event_ids;
  for (int64_t i = 0; i < size(); ++i) {
    if (!mask[i]) continue;
    out.event.push_back(event[i]);
    out.device.push_back(device[i]);
    out.value.push_back(value[i]);
    if (has_truth()) out.truth.push_back(truth[i]);
    if (!weight.empty()) out.weight.push_back(weight[i]);
    if (!order.empty()) out.order.push_back(order[i]);
    if (!correction.empty()) out.correction.push_back(correction[i]);
    out.input_row.push_back(input_row[i]);
  }
  return out;
}

EventObservations EventObservations::SubsetOfEvents(
    const std::vector<uint8_t>& event_mask) const {
  std::vector<uint8_t> mask(event.size());
  for (int64_t i = 0; i < size(); ++i) mask[i] = event_mask[event[i]];
  return Subset(mask);
}

}  // namespace macrocal
