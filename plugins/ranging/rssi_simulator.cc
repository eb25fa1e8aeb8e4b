#include "ranging/rssi_simulator.h"

#include <cmath>
#include <random>
#include <string>

namespace macrocal::ranging {

RssiSimulation SimulateRssi(const RssiSimulationOptions& o) {
  std::mt19937_64 rng(o.seed);
  std::uniform_real_distribution<double> where(0.0, o.room_m);
  std::normal_distribution<double> normal(0.0, 1.0);
  RssiSimulation sim;
  std::vector<double> x, y;
  while (static_cast<int>(x.size()) < o.devices) {
    const double px = where(rng), py = where(rng);
    bool far = true;
    for (size_t i = 0; i < x.size(); ++i) {
      far &= std::hypot(px - x[i], py - y[i]) >= o.min_distance_m;
    }
    if (!far) continue;
    x.push_back(px);
    y.push_back(py);
    sim.observations.devices.Intern("n" + std::to_string(x.size() - 1));
    sim.tx_power.push_back(o.p0_dbm + o.tx_power_sd_db * normal(rng));
    sim.rx_gain.push_back(o.rx_gain_sd_db * normal(rng));
    sim.exponent.push_back(o.exponent + o.exponent_sd * normal(rng));
  }
  PairObservations& obs = sim.observations;
  for (int32_t t = 0; t < o.devices; ++t) {
    for (int32_t r = 0; r < o.devices; ++r) {
      if (t == r) continue;
      const double d = std::hypot(x[t] - x[r], y[t] - y[r]);
      for (int k = 0; k < o.repeats; ++k) {
        obs.source.push_back(t);
        obs.target.push_back(r);
        obs.value.push_back(sim.tx_power[t] + sim.rx_gain[r] -
                            10.0 * sim.exponent[r] * std::log10(d) +
                            o.shadowing_db * normal(rng));
        obs.reference.push_back(d);
        obs.input_row.push_back(obs.size() - 1);
      }
    }
  }
  return sim;
}

}  // namespace macrocal::ranging
