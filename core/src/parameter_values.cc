#include "macrocal/parameter_values.h"

#include "macrocal/name_table.h"

namespace macrocal {

namespace {

constexpr NameTable<ParameterStatus, 7> kStatusNames{
    {{ParameterStatus::kDefault, "default"},
     {ParameterStatus::kEstimated, "estimated"},
     {ParameterStatus::kFixed, "fixed"},
     {ParameterStatus::kGaugeFixed, "gauge"},
     {ParameterStatus::kHeld, "held"},
     {ParameterStatus::kUnidentified, "unidentified"},
     {ParameterStatus::kAnchored, "anchored"}},
    "parameter status"};

}  // namespace

const char* ToString(ParameterStatus status) {
  return kStatusNames.Name(status);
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
