// The macrocal subcommands. Each Add*Command registers its options on `app`
// and stores the action to run in `run` once parsing succeeded.
#ifndef MACROCAL_APPS_COMMANDS_H_
#define MACROCAL_APPS_COMMANDS_H_

#include <CLI/CLI.hpp>
#include <functional>

namespace macrocal::cli {

using Action = std::function<int()>;

void AddSimulateCommand(CLI::App& app, Action* run);
void AddFitCommand(CLI::App& app, Action* run);
void AddApplyCommand(CLI::App& app, Action* run);
void AddCompareCommand(CLI::App& app, Action* run);

}  // namespace macrocal::cli

#endif  // MACROCAL_APPS_COMMANDS_H_
