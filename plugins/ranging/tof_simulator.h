// Simulated time-of-flight testbeds, after the paper's §6 and eq. (6).
//
// Each device has a sounder (transmitter) and a microphone with a tone
// detector (receiver). A pair (t, r) at true distance d* reports
//
//   d = (d* − B_T[t] − B_R[r] − ε) / (G_T[t] + G_R[r] − κ·|F_T[t] − F_R[r]| −
//   ω·o(φ))
//
// i.e. eq. (6) solved for the estimate d, with
//   B ≤ 0      start-up delays of the sounder and the microphone (as distance),
//   G          volume / sensitivity shares of the distance scale (sum ≤ 1),
//   F_T, F_R   sounder frequency and tone-detector centre frequency (kHz); a
//              mismatch slows the PLL lock (κ per kHz),
//   o(φ)       orientation: cos(φ − φ_mic) for the bearing φ of the receiver
//              seen from the transmitter (all boards face the same way; the
//              microphone sits in a corner at φ_mic = 45°): the tone arrives
//              louder from one side than the other, ±ω on the gain,
//   ε ≤ 0      detection lag: half-normal with σ = σ_0 + σ_1·d* (the tone
//              weakens with distance), never early; plus, if asked, a
//              Gaussian error N(0, noise_cm) on d* (with noise_free and
//              noise_cm, the data follow eq. (7) plus Gaussian noise).
// With B ≤ 0, ε ≤ 0 and 2·gain_max + ω ≤ 1 every estimate is ≥ the true
// distance, as on the real testbed.
// Distances are in cm.
#ifndef MACROCAL_PLUGINS_RANGING_TOF_SIMULATOR_H_
#define MACROCAL_PLUGINS_RANGING_TOF_SIMULATOR_H_

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "macrocal/observations.h"
#include "macrocal/status.h"

namespace macrocal::ranging {

// How devices differ. The defaults are the calibrated choice that puts the
// 32-node testbed's table near the paper's (docs/simulation.md).
struct DeviceVariation {
  double startup_mean_cm = 0.8;  // mean of |B| per device and role
  double startup_sd_cm = 0.8;    // spread of |B| (truncated at 0)
  double gain_min = 0.42;        // G uniform in [gain_min, gain_max]
  double gain_max = 0.465;
  double tx_frequency_min_khz = 4.2;
  double tx_frequency_max_khz = 4.5;
  double rx_frequency_min_khz = 4.4;
  double rx_frequency_max_khz = 4.6;
  double frequency_effect_per_khz = 1.27;  // κ
  double orientation_effect = 0.06;        // ω
  double detection_lag_sd_cm = 0.08;       // σ of the half-normal ε
  double detection_lag_relative = 0.21;    // extra σ per cm of true distance
};

enum class Layout { kCalamari, kGrid, kRandom };

struct SimulationOptions {
  Layout layout = Layout::kCalamari;
  uint64_t seed = 1;
  int grid_x = 8, grid_y = 4;  // grid layouts
  double spacing_cm = 30.0;
  int64_t devices = 1000;    // random layout
  double radius_cm = 300.0;  // neighbour radius (random)
  double min_distance_cm = 30.0;
  double mean_neighbours = 20.0;  // sets the square's size (random)
  int repeats = 1;                // estimates per ordered pair
  bool noise_free = false;        // no frequency, orientation or lag effects
  // Gross errors, as a blocked line of sight gives: this fraction of the
  // estimates (chosen from a random stream of their own, so the rest of the
  // data are those of the clean simulation) read `outlier_factor` times long.
  double outlier_fraction = 0.0;
  double outlier_factor = 1.4;
  double noise_cm = 0;   // Gaussian error on the true distance, sd
  bool weights = false;  // the CSV gets a column weight = 1/σ² (cm⁻²)
  DeviceVariation variation;
};

struct SimulatedDevice {
  std::string id;
  double x_cm, y_cm;
  double tx_bias, rx_bias, tx_gain, rx_gain;  // eq. (7) parameters, cm and 1
  double tx_frequency_khz, rx_frequency_khz;
};

struct SimulatedRow {
  int32_t transmitter, receiver;
  double measured, truth;
  // Standard deviation of the random error of the calibrated distance (cm):
  // √(σ_lag²(1 − 2/π) + noise_cm²); of `measured` it is this / the gain.
  double noise_sd_cm = 0;
  double gain = 1;       // G_T + G_R less the pair's frequency, orientation
  bool outlier = false;  // an injected gross error
};

struct Simulation {
  std::vector<SimulatedDevice> devices;
  std::vector<SimulatedRow> rows;
  bool with_outliers = false;  // the CSV gets a column `outlier` (0/1)
  bool with_weights = false;  // the CSV gets a column `weight` (1/σ², cm⁻²)
};

Result<Simulation> SimulateTof(const SimulationOptions& options);

// The simulation as an observation store (device indices as in `devices`).
PairObservations SimulationToObservations(const Simulation& simulation);

// transmitter,receiver,measured,truth,tx_frequency_khz,rx_frequency_khz
// [,weight][,outlier] with round-trip exact numbers.
std::string SimulationToCsv(const Simulation& simulation);

// The true eq. (7) parameters in the parameter-file format (model tof, unit
// cm, method "truth"), for `apply` and for tests.
nlohmann::json TrueParametersJson(const Simulation& simulation);

// The devices' positions as a positions file: device,x,y in cm.
std::string PositionsCsv(const Simulation& simulation);

}  // namespace macrocal::ranging

#endif  // MACROCAL_PLUGINS_RANGING_TOF_SIMULATOR_H_
