// ClockModel: per clock an offset and a skew, so that
//
//     global time = local time + offset + skew · 1e-6 · (local time − centre)
//
// i.e. global = offset₀ + (1 + skew·1e-6) · local with offset₀ = offset −
// skew·1e-6·centre: `offset` is the clock's correction at its own centre
// (an integer: the median integer part of its reception times, filled from
// the data and kept as a model option), in the unit of the input times (ns
// by default, or s), and `skew` its rate error in ppm (parts per million).
// Centring keeps offset and skew nearly uncorrelated and the numbers small
// for timestamps of 1e18 ns.
//
// Observations are events (event_model.h): the receptions of one radio
// broadcast by several receivers, `event,receiver,time[,truth][,delay]
// [,weight]`. A known propagation `delay` is subtracted from the time
// exactly. The calibrated reading is the global time of the reception
// (reading coefficient 1); a broadcast's receptions should agree.
//
// Gauge. Global time is only defined up to an affine map α + β·global:
// `offset + c` is an exact null direction; the scale β is a scale gauge
// (model.h): least squares would go to the trivial β = 0 (every clock
// stopped), so the core pins the reference clock's skew. Under the mean
// gauge (sum-to-zero policy) NormalizeGauge then moves a component to the
// mean of its clocks whose skew is estimated: Σ skew = 0 and the
// corrections sum to zero at all times. Option skew = false: offset-only
// clocks (skews fixed at 0), only `offset + c` remains.
//
// Options: unit ("ns" or "s"), skew (bool), time_column ("time"),
// delay_column ("delay"; "none": no delay column is used), centres
// ({receiver: integer}, filled from the data).
#ifndef MACROCAL_PLUGINS_CLOCK_CLOCK_MODEL_H_
#define MACROCAL_PLUGINS_CLOCK_CLOCK_MODEL_H_

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "macrocal/event_model.h"

namespace macrocal::clock {

struct ClockOptions {
  std::string unit = "ns";
  bool skew = true;
  std::string time_column = "time";
  std::string delay_column = "delay";  // "": none
  std::map<std::string, int64_t> centres;
};

class ClockModel : public EventModel {
 public:
  static constexpr int kOffset = 0;
  static constexpr int kSkew = 1;
  static constexpr double kPpm = 1e-6;

  explicit ClockModel(ClockOptions options);
  static Result<std::unique_ptr<EventModel>> Create(
      const nlohmann::json& options);

  std::string name() const override { return "clock"; }
  std::string device_kind() const override { return "clock"; }
  const std::vector<ParameterSpec>& parameters() const override {
    return specs_;
  }
  EventColumns columns() const override;
  std::vector<GaugeDirection> declared_gauge() const override;
  ParameterConstraints constraints() const override;
  nlohmann::json options() const override;
  // Every receiver without a centre gets the median integer part of its
  // times; fails when a centre is more than 2^63 − 1 from the times.
  Result<nlohmann::json> OptionsFromData(
      const EventObservations& observations) const override;
  double reading_coefficient() const override { return 1.0; }
  Status LinearizeReadings(const EventObservations& observations,
                           const ParameterValues& at,
                           ReadingRows* rows) const override;
  std::string unit() const override { return options_.unit; }
  void NormalizeGauge(const DeviceRegistry& registry,
                      const std::vector<int32_t>& devices,
                      ParameterValues* values) const override;
  // When a delay was subtracted and the residuals follow it (slope near −1
  // against each event's delays about their mean): the times may already
  // have had the delays removed.
  std::vector<std::string> PlausibilityNotes(
      const EventObservations& observations,
      const ParameterValues& values) const override;
  ReportSection Report(const DeviceRegistry& devices,
                       const ParameterValues& values) const override;
  // clock, offset ± σ, skew ± σ (ppm), readings, last residual.
  std::vector<std::string> SourcesTable(
      const DeviceSummary& summary) const override;

  const ClockOptions& clock_options() const { return options_; }
  // Centres by device index of `devices`; fails naming a clock without one.
  Result<std::vector<int64_t>> CentresFor(const DeviceRegistry& devices) const;

 private:
  ClockOptions options_;
  std::vector<ParameterSpec> specs_;
};

}  // namespace macrocal::clock

#endif  // MACROCAL_PLUGINS_CLOCK_CLOCK_MODEL_H_
