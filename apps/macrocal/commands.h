// The macrocal subcommands. Each Add*Command registers its flags on `app`
// (the model's or layout's flags from the registry included: the command
// line is read once before parsing to find which) and stores the action to
// run in `run` once parsing succeeded.
#ifndef MACROCAL_APPS_COMMANDS_H_
#define MACROCAL_APPS_COMMANDS_H_

#include <CLI/CLI.hpp>
#include <functional>

#include "macrocal/registry.h"

namespace macrocal::cli {

using Action = std::function<int()>;

// The command line as a whole, for the commands that look ahead in it.
struct CommandLine {
  int argc;
  char** argv;
  const Registry* registry;
};

void AddSimulateCommand(CLI::App& app, const CommandLine& line, Action* run);
void AddFitCommand(CLI::App& app, const CommandLine& line, Action* run);
void AddApplyCommand(CLI::App& app, const CommandLine& line, Action* run);
void AddCompareCommand(CLI::App& app, const CommandLine& line, Action* run);
void AddModelsCommand(CLI::App& app, const CommandLine& line, Action* run);
void AddFaultsCommand(CLI::App& app, const CommandLine& line, Action* run);
void AddReportCommand(CLI::App& app, const CommandLine& line, Action* run);

}  // namespace macrocal::cli

#endif  // MACROCAL_APPS_COMMANDS_H_
