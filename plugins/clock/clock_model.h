// ClockModel: per clock an offset and a skew, so that
//
//     global time = local time + offset + skew · 1e-6 · (local time − centre)
//
// i.e. global = offset₀ + (1 + skew·1e-6) · local with offset₀ = offset −
// skew·1e-6·centre: `offset` is the clock's correction at its own centre
// (the median integer part of its reception times, see receptions.h), in the
// unit of the input times (ns by default, or s), and `skew` its rate error
// in ppm (parts per million). Centring keeps offset and skew nearly
// uncorrelated and the numbers small for timestamps of 1e13 ns.
//
// Observations are pairs of receivers that heard the same broadcast event
// (clock_pairs.h): source a, target b, value = τ_b, reference = τ_a, τ the
// local times centred per clock. Each pair is one exactly linear row
//     (t_b − t_a) + offset_b − offset_a + 1e-6·(skew_b·τ_b − skew_a·τ_a) = 0
// ("both clocks give the event the same global time"); t_b − t_a is formed
// exactly from τ and the integer centres.
//
// Gauge. Global time is only defined up to an affine map α + β·global:
// `offset + c` is an exact null direction; the scale β is a *scale* gauge
// (model.h): every residual scales with β and least squares would go to the
// trivial β = 0 (skew = −1e6 ppm, all clocks stopped), so the core pins the
// reference clock's skew. Under the mean gauge (sum-to-zero policy)
// NormalizeGauge then moves every component to the mean of its clocks:
// Σ skew = 0 and the corrections sum to zero at all times. With the option
// skew = false (offset-only clocks) skews are fixed at 0 and only `offset +
// c` remains.
//
// Options (JSON): unit ("ns" default, or "s"), skew (bool, default true),
// time_column ("time"), delay_column ("delay"; "none" to ignore one),
// centres ({receiver: integer}, filled from the data by BuildClockModel and
// stored in the parameter file so that the offsets can be interpreted).
#ifndef MACROCAL_PLUGINS_CLOCK_CLOCK_MODEL_H_
#define MACROCAL_PLUGINS_CLOCK_CLOCK_MODEL_H_

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "clock/receptions.h"
#include "macrocal/model.h"

namespace macrocal::clock {

struct ClockOptions {
  std::string unit = "ns";
  bool skew = true;
  // Input columns: local time, and the propagation delay subtracted from it
  // ("" or "none": no delay column is used even if the file has one).
  std::string time_column = "time";
  std::string delay_column = "delay";
  std::map<std::string, int64_t> centres;
};

class ClockModel : public Model {
 public:
  static constexpr int kOffset = 0;
  static constexpr int kSkew = 1;
  static constexpr double kPpm = 1e-6;

  explicit ClockModel(ClockOptions options);
  static Result<std::unique_ptr<Model>> Create(const nlohmann::json& options);

  std::string name() const override { return "clock"; }
  std::vector<std::string> roles() const override {
    return {"first receiver", "second receiver"};
  }
  const std::vector<ParameterSpec>& parameters() const override {
    return specs_;
  }
  PairColumns columns() const override;
  std::vector<GaugeDirection> declared_gauge() const override;
  ParameterConstraints constraints() const override;
  nlohmann::json options() const override;
  Status Linearize(const PairObservations& observations,
                   const ParameterValues& at, DesignRows* rows) const override;
  // Per pair: global time by clock b − global time by clock a (the
  // synchronisation error of the pair for that event).
  std::vector<double> Calibrate(const PairObservations& observations,
                                const ParameterValues& values) const override;
  std::string calibrated_unit() const override { return options_.unit; }
  void NormalizeGauge(const std::vector<int32_t>& devices,
                      ParameterValues* values) const override;

  const ClockOptions& clock_options() const { return options_; }
  // Column names for ReadReceptions under these options.
  ReceptionColumns reception_columns() const;
  // Centres by device index of `devices`; fails naming a device without one.
  Result<std::vector<int64_t>> CentresFor(const DeviceRegistry& devices) const;
  // NormalizeGauge gets device indices: the registry they index
  // (BuildClockModel sets it to the receptions' receivers).
  void set_device_order(const DeviceRegistry& devices);

 private:
  ClockOptions options_;
  std::vector<ParameterSpec> specs_;
  std::vector<int64_t> centre_by_index_;  // for NormalizeGauge
};

// Reads receptions with the columns `options` name (ReadReceptions).
Result<Receptions> ReadClockReceptions(const nlohmann::json& options,
                                       const CsvTable& table);

// Creates the model for these receptions: `options` as for Create (without
// centres, or with centres for some receivers); every receiver without a
// given centre gets its median integer time part.
Result<std::unique_ptr<ClockModel>> BuildClockModel(
    const nlohmann::json& options, const Receptions& receptions);

// The global time by clock d at local time t under `values`.
double CorrectionAt(const ParameterValues& values, int32_t d, int64_t centre,
                    const ExactNumber& t);

}  // namespace macrocal::clock

#endif  // MACROCAL_PLUGINS_CLOCK_CLOCK_MODEL_H_
