#include "macrocal/observations.h"

namespace macrocal {

PairObservations PairObservations::Subset(
    const std::vector<uint8_t>& mask) const {
  PairObservations out;
  out.devices = devices;
  for (int64_t i = 0; i < size(); ++i) {
    if (!mask[i]) continue;
    out.source.push_back(source[i]);
    out.target.push_back(target[i]);
    out.value.push_back(value[i]);
    if (has_reference()) out.reference.push_back(reference[i]);
    if (!weight.empty()) out.weight.push_back(weight[i]);
    out.input_row.push_back(input_row[i]);
  }
  return out;
}

}  // namespace macrocal
