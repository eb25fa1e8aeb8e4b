// ParameterValues: the calibration parameters of every device, with what the
// fit could say about each one.
#ifndef MACROCAL_PARAMETER_VALUES_H_
#define MACROCAL_PARAMETER_VALUES_H_

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace macrocal {

enum class ParameterStatus : uint8_t {
  kDefault,       // not calibrated by this method: the uncalibrated value
  kEstimated,     // determined by the data
  kFixed,         // held at its default by an option of the model or method
  kGaugeFixed,    // set by the gauge choice (reference device)
  kHeld,          // the data cannot separate it from another parameter of the
                  // same device: held at its default (see the fit notes)
  kUnidentified,  // no observation constrains it: no value
  kAnchored,      // held at a value the user gave (a hold or an anchor)
};

const char* ToString(ParameterStatus status);

class ParameterValues {
 public:
  ParameterValues() = default;
  ParameterValues(int32_t num_devices, const std::vector<double>& defaults);

  int32_t num_devices() const { return num_devices_; }
  int num_slots() const { return num_slots_; }
  double value(int32_t device, int slot) const {
    return values_[Index(device, slot)];
  }
  double& value(int32_t device, int slot) {
    return values_[Index(device, slot)];
  }
  ParameterStatus status(int32_t device, int slot) const {
    return status_[Index(device, slot)];
  }
  void set_status(int32_t device, int slot, ParameterStatus s) {
    status_[Index(device, slot)] = s;
  }
  // True when the value may be used in a prediction (everything except
  // kUnidentified).
  bool usable(int32_t device, int slot) const {
    return status(device, slot) != ParameterStatus::kUnidentified;
  }
  const std::vector<double>& raw() const { return values_; }

 private:
  size_t Index(int32_t device, int slot) const {
    return static_cast<size_t>(device) * num_slots_ + slot;
  }
  int32_t num_devices_ = 0;
  int num_slots_ = 0;
  std::vector<double> values_;
  std::vector<ParameterStatus> status_;
};

}  // namespace macrocal

#endif  // MACROCAL_PARAMETER_VALUES_H_
