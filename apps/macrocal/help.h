// Help generated from the registry and the CLI's own flags
// (help_command.cc): the listings of --help, --help-all, the manual page,
// bash completion, and the message for an unknown command.
#ifndef MACROCAL_APPS_HELP_H_
#define MACROCAL_APPS_HELP_H_

#include <CLI/CLI.hpp>
#include <string>

#include "commands.h"
#include "macrocal/registry.h"

namespace macrocal::cli {

// Every model with its kind, summary, methods and options (flags).
std::string ModelsHelp(const Registry& registry);
// Every simulator layout with its options.
std::string LayoutsHelp(const Registry& registry);
// The footer of `macrocal --help`: models and their methods, layouts, and
// where the rest is.
std::string TopHelpFooter(const Registry& registry);
// "macrocal: unknown command 'fitt'; commands: ... (did you mean 'fit'?)".
std::string UnknownCommand(CLI::App& app, const std::string& word);
// The help of the program and of every command.
std::string HelpAll(CLI::App& app);
// The manual page (roff, man(7) macros).
std::string ManPage(CLI::App& app, const Registry& registry);
// A bash completion script: commands, every command's flags (with every
// model's or layout's option flags), and the values of --model, --method,
// layouts and options with fixed choices.
std::string BashCompletion(CLI::App& app, const Registry& registry);
// `macrocal man` and `macrocal completion bash`.
void AddDocsCommands(CLI::App& app, const CommandLine& line, Action* run);

}  // namespace macrocal::cli

#endif  // MACROCAL_APPS_HELP_H_
