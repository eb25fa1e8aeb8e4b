// RssiModel: received signal strength ranging, log-distance path loss with a
// transmit power per transmitter and a receive gain per receiver.
//
//   RSSI = P_T[t] + G_R[r] − 10 η log10(d* / 1 m) + shadowing
//
// RSSI in dBm (column `measured`), d* the true distance in metres (column
// `truth`, must be > 0), P_T the power the transmitter t delivers at 1 m
// (dBm), G_R the receiver r's gain offset (dB) and η the path-loss exponent
// (dimensionless). The model is linear in (P_T, G_R, η) once d* is known, so
// fitting needs the true distance of every link; the target of the fit is
// the measured RSSI.
//
// The calibration function inverts the model: the distance estimate of a
// reading is
//
//   d̂ = 10^((P_T[t] + G_R[r] − RSSI) / (10 η))   metres
//
// (the median-unbiased estimate under log-normal shadowing; NaN when η ≤ 0
// or a parameter is not usable).
//
// Uncalibrated device: P_T = tx_power − 20 log10(4π f / c) (Friis free-space
// loss at 1 m, isotropic antennas: −40.2 dB at 2440 MHz), G_R = 0 dB,
// η = `exponent_default` (2, free space).
//
// Gauge: adding c to every P_T and subtracting it from every G_R of a
// connected component changes no prediction; declared, fixed per component by
// the core. η is not in the gauge (the distances vary).
//
// Options (JSON; `--option key=value` on the command line):
//   exponent          "global" (one η for the whole network, default),
//                     "receiver" (one η per receiver) or "fixed" (η held
//                     at exponent_default)
//   exponent_default  uncalibrated η (default 2)
//   tx_power          nominal transmit power in dBm (default 0)
//   frequency         carrier in MHz (default 2440), for the default P_T
//   channel           IEEE 802.15.4 channel 11..26 instead of frequency:
//                     f = 2405 + 5 (channel − 11) MHz
//   swap_direction    read the `receiver` column as the transmitter and
//                     `transmitter` as the receiver (default false)
//   value_column      CSV column of the RSSI (default "measured")
//   output            "distance" (default): Calibrate gives d̂ in m, to be
//                     compared with `truth`; "rss": the roles of the columns
//                     swap — `truth` is read as the input and `measured` as
//                     the known answer — and Calibrate gives the RSSI the
//                     model predicts at the true distance (dBm), so that
//                     `compare` reports the error of predicted RSS in dB.
//                     The fitted parameters are the same in both modes.
#ifndef MACROCAL_PLUGINS_RANGING_RSSI_MODEL_H_
#define MACROCAL_PLUGINS_RANGING_RSSI_MODEL_H_

#include <memory>
#include <string>
#include <vector>

#include "macrocal/model.h"
#include "macrocal/status.h"

namespace macrocal::ranging {

enum class ExponentMode { kGlobal, kPerReceiver, kFixed };
enum class RssiOutput { kDistance, kRss };

struct RssiOptions {
  ExponentMode exponent = ExponentMode::kGlobal;
  double exponent_default = 2.0;
  double tx_power_dbm = 0.0;
  double frequency_mhz = 2440.0;
  int channel = 0;  // 0: not given (frequency_mhz in force)
  bool swap_direction = false;
  std::string value_column = "measured";
  RssiOutput output = RssiOutput::kDistance;
};

// Free-space (Friis) received power at 1 m from an isotropic transmitter of
// `tx_power_dbm` at `frequency_mhz`, in dBm.
double FreeSpacePowerAt1m(double tx_power_dbm, double frequency_mhz);

class RssiModel : public Model {
 public:
  enum Slot { kTxPower = 0, kRxGain = 1, kExponent = 2 };

  explicit RssiModel(RssiOptions options);
  static Result<std::unique_ptr<Model>> Create(const nlohmann::json& options);

  // In output "rss" the reference column is the RSSI, not a distance.
  bool reference_is_distance() const override {
    return options_.output == RssiOutput::kDistance;
  }
  std::string name() const override { return "rssi"; }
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
  std::string calibrated_unit() const override {
    return options_.output == RssiOutput::kRss ? "dBm" : "m";
  }
  // The fit is to the RSSI: residuals (predicted − measured) are in dB.
  std::string residual_unit() const override { return "dB"; }
  std::vector<std::string> PlausibilityNotes(
      const PairObservations& observations,
      const ParameterValues& values) const override;

  // The uncalibrated transmit power at 1 m, dBm.
  double default_tx_power() const { return specs_[kTxPower].default_value; }

 private:
  RssiOptions options_;
  std::vector<ParameterSpec> specs_;
};

}  // namespace macrocal::ranging

#endif  // MACROCAL_PLUGINS_RANGING_RSSI_MODEL_H_
