// Simulated RSS networks with a known answer, for tests and examples.
//
// Devices sit uniformly at random in a square room (side `room_m`, metres),
// at least `min_distance_m` apart. Every device has a transmit power at 1 m
// P_T ~ N(p0_dbm, tx_power_sd_db), a receive gain G_R ~ N(0, rx_gain_sd_db)
// and, per receiver, a path-loss exponent η ~ N(exponent, exponent_sd)
// (exponent_sd = 0: one η for the network). Every ordered pair (t, r) gives
// `repeats` readings
//
//   RSSI = P_T[t] + G_R[r] − 10 η[r] log10(d*) + X,   X ~ N(0, shadowing_db)
//
// in dBm, with d* the true distance in metres. Seeded (std::mt19937_64).
#ifndef MACROCAL_PLUGINS_RANGING_RSSI_SIMULATOR_H_
#define MACROCAL_PLUGINS_RANGING_RSSI_SIMULATOR_H_

#include <cstdint>
#include <vector>

#include "macrocal/observations.h"

namespace macrocal::ranging {

struct RssiSimulationOptions {
  uint64_t seed = 1;
  int devices = 20;
  double room_m = 10.0;
  double min_distance_m = 0.5;
  double p0_dbm = -40.0;
  double tx_power_sd_db = 3.0;
  double rx_gain_sd_db = 3.0;
  double exponent = 2.0;
  double exponent_sd = 0.0;
  double shadowing_db = 1.0;
  int repeats = 1;
};

struct RssiSimulation {
  PairObservations observations;  // value = RSSI (dBm), reference = d* (m)
  std::vector<double> tx_power;   // per device, dBm
  std::vector<double> rx_gain;    // per device, dB
  std::vector<double> exponent;   // per device (as receiver)
};

RssiSimulation SimulateRssi(const RssiSimulationOptions& options);

}  // namespace macrocal::ranging

#endif  // MACROCAL_PLUGINS_RANGING_RSSI_SIMULATOR_H_
