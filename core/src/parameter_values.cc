#include "macrocal/parameter_values.h"

namespace macrocal {

const char* ToString(ParameterStatus status) {
  switch (status) {
    case ParameterStatus::kDefault:
      return "default";
    case ParameterStatus::kEstimated:
      return "estimated";
    case ParameterStatus::kFixed:
      return "fixed";
    case ParameterStatus::kGaugeFixed:
      return "gauge";
    case ParameterStatus::kHeld:
      return "held";
    case ParameterStatus::kUnidentified:
      return "unidentified";
    case ParameterStatus::kAnchored:
      return "anchored";
  }
  return "unknown";
}

ParameterValues::ParameterValues(int32_t num_devices,
                                 const std::vector<double>& defaults)
    : num_devices_(num_devices),
      num_slots_(static_cast<int>(defaults.size())),
      values_(static_cast<size_t>(num_devices) * defaults.size()),
      status_(values_.size(), ParameterStatus::kDefault) {
  for (int32_t d = 0; d < num_devices; ++d) {
    for (int s = 0; s < num_slots_; ++s) value(d, s) = defaults[s];
  }
}

}  // namespace macrocal
