// TofFullModel: time-of-flight ranging with the frequency term of
// Whitehouse & Culler 2002, eq. (6).
//
//   d̂* = B_T[t] + B_R[r] + (G_T[t] + G_R[r]) · d + k · s(F_T[t] − F_R[r]) · d
//
// d is the raw distance estimate of the pair (transmitter t, receiver r), d̂*
// the calibrated distance, fitted to the true distance d* (column `truth`).
// B in the distance unit (option `unit`), G dimensionless, F the sounder
// frequency (F_T) and the tone detector's centre frequency (F_R) in kHz, k in
// 1/kHz. s is a smooth surrogate for |x|, the Huber function: s(x) = x²/(2ε)
// for |x| ≤ ε, |x| − ε/2 beyond (ε = `epsilon_khz`, default 0.03 kHz). It is
// continuously differentiable where F_T = F_R, and exactly |x| − ε/2 (the
// constant is absorbed by the gains) for mismatches beyond ε, so that a
// frequency the data cannot see is exactly, not nearly, confounded with the
// gain and reported as such.
//
// k is a fixed option, not estimated: k and the scale of the frequencies are
// confounded (k·|F_T − F_R| = (k/a)·|a·F_T − a·F_R|), so only their product is
// seen. The default k = −1.27 / kHz is the simulator's κ with the paper's sign
// convention (a mismatch makes the PLL lock later, the estimate longer, and
// the calibrated gain smaller).
//
// Defaults (an uncalibrated device): B = 0, F_T and F_R the nominal
// frequencies (options, 4.3 and 4.5 kHz: the Calamari sounder and tone
// detector), and G = (1 − k·s(F_T0 − F_R0)) / 2 so that d̂* = d.
//
// The orientation term of eq. (6) is not modelled: the observation files
// carry no bearing, so it stays in the residual (docs/tof-full-model.md).
//
// Gauge (declared, fixed by the core per component):
//   tx_bias + c, rx_bias − c;  tx_gain + c, rx_gain − c;
//   tx_frequency + c, rx_frequency + c (only differences of F are seen).
// Not a continuous gauge but a discrete ambiguity: F → 2·m − F for every
// device (mirror about any m) changes no |F_T − F_R|; the fit returns the
// mirror image its starting point leads to (transmitters below receivers on
// average, as on the Calamari hardware).
//
// A transmitter whose frequency lies below (or above) every receiver it is
// heard by only enters through k·(F_R − F_T)·d: its F_T cannot be separated
// from its gain. The core then holds F_T (marked "hold first") and says so.
//
// The model is nonlinear (Model::nonlinear): Linearize returns the Taylor
// expansion at `at`, and the core iterates Gauss–Newton with step halving.
// InitialValues starts the joint fit from the eq. (7) fit (TofModel), spreads
// the frequencies by the gain each device's eq. (7) fit lost, and improves
// each frequency in turn by a grid search (docs/tof-full-model.md).
#ifndef MACROCAL_PLUGINS_RANGING_TOF_FULL_MODEL_H_
#define MACROCAL_PLUGINS_RANGING_TOF_FULL_MODEL_H_

#include <memory>
#include <string>
#include <vector>

#include "macrocal/model.h"
#include "macrocal/status.h"

namespace macrocal::ranging {

struct TofFullOptions {
  std::string unit = "m";
  double k_per_khz = -1.27;       // frequency effect k (1/kHz), fixed
  double epsilon_khz = 0.03;      // width of the smoothed corner of |x|
  double tx_frequency_khz = 4.3;  // nominal sounder frequency (default F_T)
  double rx_frequency_khz = 4.5;  // nominal detector frequency (default F_R)
  bool fixed_frequency = false;   // hold every F at its nominal value
};

class TofFullModel : public Model {
 public:
  enum Slot {
    kTxBias = 0,
    kRxBias = 1,
    kTxGain = 2,
    kRxGain = 3,
    kTxFrequency = 4,
    kRxFrequency = 5
  };

  explicit TofFullModel(TofFullOptions options);
  static Result<std::unique_ptr<Model>> Create(const nlohmann::json& options);

  bool reference_is_distance() const override { return true; }
  std::string name() const override { return "tof-full"; }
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
  bool nonlinear() const override { return true; }
  Status InitialValues(const PairObservations& observations,
                       ParameterValues* values) const override;
  Status Linearize(const PairObservations& observations,
                   const ParameterValues& at, DesignRows* rows) const override;
  std::vector<double> Calibrate(const PairObservations& observations,
                                const ParameterValues& values) const override;
  std::string calibrated_unit() const override { return options_.unit; }

  // The smooth |x| and its derivative.
  double SmoothAbs(double x) const;
  double SmoothAbsDerivative(double x) const;
  const TofFullOptions& full_options() const { return options_; }

 private:
  void CoordinateSearch(const PairObservations& observations,
                        ParameterValues* values) const;

  TofFullOptions options_;
  std::vector<ParameterSpec> specs_;
};

}  // namespace macrocal::ranging

#endif  // MACROCAL_PLUGINS_RANGING_TOF_FULL_MODEL_H_
