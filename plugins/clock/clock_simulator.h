// Simulated reference-broadcast networks (seeded).
//
// N clocks at stratified random positions on a line of B units; B
// broadcasters at 0.5, 1.5, …; a clock hears a broadcaster within `range`
// (default 0.75: neighbouring broadcast domains overlap, so clocks near a
// boundary are gateways and the network is multi-hop). Each broadcaster
// sends `events` broadcasts at uniformly random true times in [start, start
// + duration]. Clock i has true global = offset_i + (1 + skew_i·1e-6)·local
// (offset ~ N(0, offset_sd) ns, skew ~ N(0, skew_sd) ppm): it time-stamps a
// broadcast sent at true time T at local (T − offset_i)/(1 + skew_i·1e-6) +
// jitter·N(0, 1). Times are in ns, kept to 1e-4 ns (computed in long double,
// written exactly). Propagation delay is taken as known and zero.
#ifndef MACROCAL_PLUGINS_CLOCK_CLOCK_SIMULATOR_H_
#define MACROCAL_PLUGINS_CLOCK_CLOCK_SIMULATOR_H_

#include <cstdint>
#include <string>
#include <vector>

#include "macrocal/event_observations.h"
#include "macrocal/status.h"

namespace macrocal::clock {

struct ClockSimulationOptions {
  int clocks = 24;
  int broadcasters = 4;
  int events = 60;      // per broadcaster
  double range = 0.75;  // hearing range, in broadcaster spacings
  double offset_sd_ns = 1e6;
  double skew_sd_ppm = 20;
  double jitter_ns = 50;
  double duration_s = 60;
  double start_ns = 5e12;
  uint64_t seed = 1;
};

struct ClockSimulation {
  EventObservations receptions;   // with truth
  std::vector<double> offset_ns;  // true, global at local time 0
  std::vector<double> skew_ppm;   // true
  std::vector<double> position;   // on the line
  ClockSimulationOptions options;
};

Result<ClockSimulation> SimulateClocks(const ClockSimulationOptions& options);

// event,receiver,time,truth with every time written exactly (4 decimals).
std::string SimulationToCsv(const ClockSimulation& simulation);
// The true parameters as JSON: per clock offset (ns, at local 0) and skew.
std::string TrueClocksJson(const ClockSimulation& simulation);
// Exact decimal text of a time (4 decimals).
std::string FormatTime(const ExactNumber& t);

}  // namespace macrocal::clock

#endif  // MACROCAL_PLUGINS_CLOCK_CLOCK_SIMULATOR_H_
