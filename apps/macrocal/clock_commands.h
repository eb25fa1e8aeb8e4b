// The clock model's paths through fit, compare and simulate: its input is
// receptions of broadcast events (event, receiver, time), not pairs, so the
// subcommands hand it to the clock plugin (plugins/clock) instead of the
// pair reader and the generic method table.
#ifndef MACROCAL_APPS_CLOCK_COMMANDS_H_
#define MACROCAL_APPS_CLOCK_COMMANDS_H_

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "clock/clock_simulator.h"

namespace macrocal::cli {

struct ClockRunArgs {
  nlohmann::json model_options;
  std::vector<std::string> strategies;  // fit: one; compare: empty = both
  std::string gauge = "sum-to-zero";
  std::string reference;
  std::string loss = "squared";
  std::string input;
  std::string output = "-";
  std::string format = "auto";
  uint64_t seed = 1;
  double train_fraction = 0.5;
};

int RunClockFit(const ClockRunArgs& args);
int RunClockCompare(const ClockRunArgs& args);
int RunClockSimulate(const clock::ClockSimulationOptions& options,
                     const std::string& output, const std::string& truth);

}  // namespace macrocal::cli

#endif  // MACROCAL_APPS_CLOCK_COMMANDS_H_
