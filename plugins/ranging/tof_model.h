// TofModel: acoustic (or UWB) time-of-flight ranging, Whitehouse & Culler
// 2002, eq. (7).
//
//   d̂* = B_T[t] + B_R[r] + (G_T[t] + G_R[r]) · d
//
// d is the raw distance estimate of the pair (transmitter t, receiver r) and
// d̂* the calibrated distance, fitted to the true distance d* (column
// `truth`). Biases B are in the distance unit of the data (option `unit`,
// default "m"); gains G are dimensionless. An uncalibrated device has B = 0,
// G = ½, so that d̂* = d.
//
// A device that sees a single distance cannot have bias and gain separated;
// its bias is then held at 0 and the gain takes the whole correction (the
// error of an uncalibrated device is mostly proportional).
//
// Gauge: adding c to every B_T and subtracting it from every B_R of a
// connected component changes no prediction; likewise for the gains. Both
// directions are declared; the core fixes them per component.
//
// Options (JSON, also CLI flags):
//   unit        distance unit of `measured` and `truth` (a label, e.g. "cm")
//   tie_tx_rx   one bias (and one gain) per device for both roles: a UWB
//               antenna delay is one number per device. Removes the gauge on
//               networks with odd cycles.
//   fixed_gain  hold every gain at ½ (bias-only calibration).
//   units       "distance" (default), or "dw1000": also give every device's
//               antenna delay as Decawave DW1000 register values (integer
//               TX and RX delays, Derived; docs/tof-model.md): the bias
//               with its sign flipped in units of 1/(128 · 499.2 MHz) of
//               time of flight, c/(128 · 499.2 MHz) ≈ 4.6917 mm of range,
//               split equally between TX and RX (Decawave APS014). Needs
//               the unit m, cm or mm.
//
// Files with a column `receive_power` (dBm) get a note when the residuals
// depend on it (DiagnosticColumn).
#ifndef MACROCAL_PLUGINS_RANGING_TOF_MODEL_H_
#define MACROCAL_PLUGINS_RANGING_TOF_MODEL_H_

#include <memory>
#include <string>
#include <vector>

#include "macrocal/model.h"
#include "macrocal/status.h"

namespace macrocal::ranging {

struct TofOptions {
  std::string unit = "m";
  bool tie_tx_rx = false;
  bool fixed_gain = false;
  bool dw1000 = false;  // units=dw1000
};

// The range of one DW1000 time unit, 1/(128 · 499.2 MHz) of time of
// flight: c / (128 · 499.2e6) m.
inline constexpr double kDw1000UnitMetres = 299792458.0 / (128.0 * 499.2e6);

// Metres per distance unit: m, cm, mm; 0 for any other label.
double MetresPerUnit(const std::string& unit);

// The CSV layout of ranging observations: transmitter, receiver, measured,
// truth (> 0), weight. Shared by the tof and tof-full models.
PairColumns RangingColumns();

class TofModel : public Model {
 public:
  enum Slot { kTxBias = 0, kRxBias = 1, kTxGain = 2, kRxGain = 3 };

  explicit TofModel(TofOptions options);
  static Result<std::unique_ptr<Model>> Create(const nlohmann::json& options);

  std::string name() const override { return "tof"; }
  std::vector<std::string> roles() const override {
    return {"transmitter", "receiver"};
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
  std::vector<double> Calibrate(const PairObservations& observations,
                                const ParameterValues& values) const override;
  std::string calibrated_unit() const override { return options_.unit; }
  bool metric_predictions() const override { return true; }
  bool reference_is_distance() const override { return true; }
  // The target is the truth itself: ∂residual/∂truth = −1 on every row.
  Status ReferenceSlopes(const PairObservations& observations,
                         const ParameterValues& at,
                         std::vector<double>* slopes) const override;
  std::vector<std::string> PlausibilityNotes(
      const PairObservations& observations,
      const ParameterValues& values) const override;
  // units=dw1000: tx_antenna_delay and rx_antenna_delay (DW1000 units).
  DerivedQuantities Derived(const DeviceRegistry& devices,
                            const ParameterValues& values,
                            const SlotCovariance& covariance) const override;

 private:
  TofOptions options_;
  std::vector<ParameterSpec> specs_;
};

}  // namespace macrocal::ranging

#endif  // MACROCAL_PLUGINS_RANGING_TOF_MODEL_H_
