// Event models for tests of core/ (no sensor physics).
//
// LinearSensorModel: per device an `offset` (unit "u", default 0) and a
// `gain` (default 1): calibrated = offset + gain · value, reading
// coefficient 0. Gauge: offset + c (linear) and the scale of the calibrated
// values (a scale gauge on the gain), as a sensor array's temperature scale.
//
// ShiftModel: per device a `shift` (default 0): calibrated = value + shift,
// reading coefficient 1 (as a clock's offset). Gauge: shift + c.
#ifndef MACROCAL_TESTS_TESTING_TEST_EVENT_MODELS_H_
#define MACROCAL_TESTS_TESTING_TEST_EVENT_MODELS_H_

#include <string>
#include <vector>

#include "macrocal/event_model.h"

namespace macrocal::testing {

class LinearSensorModel : public EventModel {
 public:
  LinearSensorModel() {
    specs_ = {{"offset", "u", 0.0, 0, "added", false},
              {"gain", "1", 1.0, 0, "multiplies the reading", false}};
  }
  std::string name() const override { return "test-linear-sensor"; }
  std::string device_kind() const override { return "sensor"; }
  const std::vector<ParameterSpec>& parameters() const override {
    return specs_;
  }
  EventColumns columns() const override {
    EventColumns c;
    c.device = "sensor";
    c.device_kind = "sensor";
    return c;
  }
  std::vector<GaugeDirection> declared_gauge() const override {
    return {{"offset + c", {1, 0}, false},
            {"scale x lambda (offset and gain of every sensor)", {0, 1}, true}};
  }
  double reading_coefficient() const override { return 0; }
  Status LinearizeReadings(const EventObservations& obs, const ParameterValues&,
                           ReadingRows* rows) const override {
    rows->slots = {0, 1};
    rows->coefficients.resize(static_cast<size_t>(obs.size()) * 2);
    rows->offset.assign(obs.size(), 0.0);
    for (int64_t i = 0; i < obs.size(); ++i) {
      rows->coefficients[2 * i] = 1.0;
      rows->coefficients[2 * i + 1] = obs.value[i].ToDouble();
    }
    return Status::Ok();
  }
  std::string unit() const override { return "u"; }
  // Mean gain 1 and mean offset 0 over the component.
  void NormalizeGauge(const DeviceRegistry&,
                      const std::vector<int32_t>& devices,
                      ParameterValues* values) const override {
    double gain = 0, offset = 0;
    for (int32_t d : devices) gain += values->value(d, 1);
    gain /= static_cast<double>(devices.size());
    for (int32_t d : devices) {
      values->value(d, 0) /= gain;
      values->value(d, 1) /= gain;
      offset += values->value(d, 0);
    }
    offset /= static_cast<double>(devices.size());
    for (int32_t d : devices) values->value(d, 0) -= offset;
  }

 private:
  std::vector<ParameterSpec> specs_;
};

class ShiftModel : public EventModel {
 public:
  ShiftModel() { specs_ = {{"shift", "u", 0.0, 0, "added", false}}; }
  std::string name() const override { return "test-shift"; }
  std::string device_kind() const override { return "clock"; }
  const std::vector<ParameterSpec>& parameters() const override {
    return specs_;
  }
  EventColumns columns() const override { return {}; }
  std::vector<GaugeDirection> declared_gauge() const override {
    return {{"shift + c", {1}, false}};
  }
  double reading_coefficient() const override { return 1; }
  Status LinearizeReadings(const EventObservations& obs, const ParameterValues&,
                           ReadingRows* rows) const override {
    rows->slots = {0};
    rows->coefficients.assign(obs.size(), 1.0);
    rows->offset.assign(obs.size(), 0.0);
    return Status::Ok();
  }
  std::string unit() const override { return "u"; }

 private:
  std::vector<ParameterSpec> specs_;
};

}  // namespace macrocal::testing

#endif  // MACROCAL_TESTS_TESTING_TEST_EVENT_MODELS_H_
