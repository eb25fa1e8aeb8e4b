// Simulated sensor arrays under a shared stimulus (seeded).
//
// N sensors in G groups (sites; contiguous blocks of sensor indices, s0 …
// s(N−1)); every group sees a stimulus of its own, sampled at E instants
// t_e = e · duration / (E − 1) (s):
//     x_g(t) = mean + g·site_step + amplitude · sin(2π t / period + g) +
//              drift · t / duration
// (a diurnal curve plus a linear drift; amplitude 0 and drift 0 give a
// constant stimulus). Sensor i has true calibration truth = offset_i +
// gain_i · reading, offset ~ N(0, offset_sd), gain ~ N(1, gain_sd) (a gain
// ≤ 0.05 is drawn again): it reads (x − offset_i) / gain_i + noise·N(0, 1),
// written to 4 decimals; each reading is missing with probability
// `missing`. Groups share no event, so each is a connected component of
// its own, unless `movers` > 0: then the last `movers` sensors of every
// group but the last move to the next group's site halfway through the
// instants (from instant E/2 on they read that group's stimulus), and link
// the two sites into one component.
#ifndef MACROCAL_PLUGINS_TEMPERATURE_TEMPERATURE_SIMULATOR_H_
#define MACROCAL_PLUGINS_TEMPERATURE_TEMPERATURE_SIMULATOR_H_

#include <cstdint>
#include <string>
#include <vector>

#include "macrocal/event_observations.h"
#include "macrocal/status.h"

namespace macrocal::temperature {

struct TemperatureSimulationOptions {
  int sensors = 8;
  int events = 200;  // per group
  int groups = 1;
  double mean = 20;         // °C
  double site_step = 5;     // °C between the groups' means
  double amplitude = 5;     // °C
  double drift = 2;         // °C over the whole span
  double period = 86400;    // s
  double duration = 86400;  // s
  double offset_sd = 0.5;   // °C
  double gain_sd = 0.05;
  double noise = 0.05;  // °C
  double missing = 0;   // probability a reading is missing
  int movers = 0;       // sensors per group that move to the next site
  uint64_t seed = 1;
};

struct TemperatureSimulation {
  EventObservations readings;  // with truth and order (the time, s)
  std::vector<double> offset;  // true: truth = offset + gain · reading
  std::vector<double> gain;
  std::vector<int> group;  // at the first instant
  TemperatureSimulationOptions options;
};

Result<TemperatureSimulation> SimulateTemperature(
    const TemperatureSimulationOptions& options);

// event,sensor,value,truth,time (values and truths to 4 decimals, times in
// whole seconds).
std::string SimulationToCsv(const TemperatureSimulation& simulation);
// The true parameters in the parameter-file schema (the model's offset at
// its centre, the median reading, and gain), with each sensor's first
// group.
std::string TrueSensorsJson(const TemperatureSimulation& simulation);

}  // namespace macrocal::temperature

#endif  // MACROCAL_PLUGINS_TEMPERATURE_TEMPERATURE_SIMULATOR_H_
