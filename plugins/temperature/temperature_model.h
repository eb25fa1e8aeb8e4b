// TemperatureModel: per sensor an offset and a gain, so that
//
//     calibrated = centre + offset + gain · (value − centre)
//
// i.e. calibrated = offset₀ + gain · value with offset₀ = offset + (1 −
// gain)·centre: `offset` is the sensor's correction at the reading
// `centre` (in the unit of the readings, °C by default) and `gain` its
// dimensionless scale (default 1: an uncalibrated sensor reads the
// stimulus as it is). `centre` is one number for the whole array, the
// median of all readings rounded to an integer unless given (filled from
// the data and kept as a model option); centre = 0 gives the plain form
// offset + gain · value. Centring keeps offset and gain nearly
// uncorrelated (readings of 20–30 °C that vary by a few degrees) and the
// offsets readable; calibrated values do not depend on it (the gauges
// below are the same in either form).
//
// Observations are events (event_model.h): instants of a shared stimulus
// read by co-located sensors, `event,sensor,value[,truth][,weight][,time]`.
// The reading coefficient is 0 (the value enters through the gain's
// coefficient, value − centre, as a double: temperatures are small numbers).
//
// Gauge. A calibrated temperature scale is only defined up to an affine map
// α + β·x: `offset + c` is an exact null direction; the scale β is a scale
// gauge (model.h: least squares would go to β = 0, every sensor reading
// zero), so the core pins the reference sensor's gain. Under the mean gauge
// (sum-to-zero) NormalizeGauge then moves a component to the mean of its
// sensors whose gain is estimated: mean gain 1 and mean offset 0 (so also
// mean offset₀ 0). Under the reference gauge the reference sensor keeps
// gain 1 and offset 0. Option gain = false: offset-only sensors (gains
// fixed at 1), only `offset + c` remains.
//
// Identifiability: a gain is seen only through the variation of the
// stimulus. A sensor whose readings are not significantly correlated with
// those of the sensors it shares events with (|t| < 3 for the slope of its
// readings against theirs, or readings that do not vary at all) saw no
// variation its gain could be fitted to: the data-derived option
// `constant_stimulus` lists it with its mean reading ȳ, and its reading
// enters as centre + offset + gain·(ȳ − centre) + (value − ȳ): the gain's
// coefficient is constant, the core cannot separate it from the offset and
// holds it at 1 (status held: no number is made up), and the note says why.
//
// Options: unit (any label, "°C"), gain (bool), value_column ("value"),
// order_column ("time"; "none": no order column; absent in a file: none),
// centre (number; filled from the data), constant_stimulus ({sensor: mean
// reading}; filled from the data).
#ifndef MACROCAL_PLUGINS_TEMPERATURE_TEMPERATURE_MODEL_H_
#define MACROCAL_PLUGINS_TEMPERATURE_TEMPERATURE_MODEL_H_

#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "macrocal/event_model.h"

namespace macrocal::temperature {

struct TemperatureOptions {
  std::string unit = "°C";
  bool gain = true;
  std::string value_column = "value";
  std::string order_column = "time";  // "": none
  std::optional<double> centre;       // nullopt: from the data
  // Sensors whose stimulus did not vary, with their mean reading; nullopt:
  // from the data.
  std::optional<std::map<std::string, double>> constant_stimulus;
};

class TemperatureModel : public EventModel {
 public:
  static constexpr int kOffset = 0;
  static constexpr int kGain = 1;

  explicit TemperatureModel(TemperatureOptions options);
  static Result<std::unique_ptr<EventModel>> Create(
      const nlohmann::json& options);

  std::string name() const override { return "temperature"; }
  std::string device_kind() const override { return "sensor"; }
  const std::vector<ParameterSpec>& parameters() const override {
    return specs_;
  }
  EventColumns columns() const override;
  std::vector<GaugeDirection> declared_gauge() const override;
  ParameterConstraints constraints() const override;
  nlohmann::json options() const override;
  // The centre, when not given: the median reading rounded to an integer;
  // the sensors whose stimulus did not vary, when not given (above).
  Result<nlohmann::json> OptionsFromData(
      const EventObservations& observations) const override;
  double reading_coefficient() const override { return 0.0; }
  Status LinearizeReadings(const EventObservations& observations,
                           const ParameterValues& at,
                           ReadingRows* rows) const override;
  std::string unit() const override { return options_.unit; }
  void NormalizeGauge(const DeviceRegistry& registry,
                      const std::vector<int32_t>& devices,
                      ParameterValues* values) const override;
  // A gain ≤ 0; a gain the stimulus did not identify (a sensor of
  // constant_stimulus, or one whose events' estimated stimulus varies no
  // more than twice the reading noise the fit leaves); gains of a component
  // whose shrinkage by the scale pin, (N/2)·noise²/var, exceeds 1 %.
  std::vector<std::string> PlausibilityNotes(
      const EventObservations& observations,
      const ParameterValues& values) const override;
  ReportSection Report(const DeviceRegistry& devices,
                       const ParameterValues& values) const override;

  const TemperatureOptions& temperature_options() const { return options_; }
  // The centre in force (0 when neither given nor filled yet).
  double centre() const { return options_.centre.value_or(0.0); }

 private:
  TemperatureOptions options_;
  std::vector<ParameterSpec> specs_;
};

}  // namespace macrocal::temperature

#endif  // MACROCAL_PLUGINS_TEMPERATURE_TEMPERATURE_MODEL_H_
