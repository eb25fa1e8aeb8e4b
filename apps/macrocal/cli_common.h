// Shared pieces of the macrocal subcommands: exit codes, error printing,
// writing outputs, and the model flags the registry defines.
#ifndef MACROCAL_APPS_CLI_COMMON_H_
#define MACROCAL_APPS_CLI_COMMON_H_

#include <CLI/CLI.hpp>
#include <deque>
#include <nlohmann/json.hpp>
#include <ostream>
#include <string>
#include <vector>

#include "macrocal/registry.h"
#include "macrocal/row_filter.h"
#include "macrocal/status.h"

namespace macrocal::cli {

// 0 success; 2 bad usage or bad input; 1 a fit or write that failed.
int ExitCode(const Status& status);
// Prints "macrocal <command>: error: <message>" to stderr; returns the code.
int Fail(const std::string& command, const Status& status);

// The flag of an option: "tie_tx_rx" -> "--tie-tx-rx".
std::string FlagName(const std::string& option);
// The flag of a plugin's option: FlagName, except that an option named as a
// flag of the commands it reaches gets its plugin's name in front ("output"
// of rssi -> "--rssi-output"); `layout`: a simulator's option (simulate).
std::string PluginFlagName(const std::string& option, const std::string& plugin,
                           bool layout);

// The options of one plugin (a model or a simulator layout) as flags, plus
// `--option key=value` for any of them.
class PluginFlags {
 public:
  // Adds a flag for every option of `specs` that a user sets (not those
  // filled from data), skipping names `app` already has.
  void Add(CLI::App* app, const std::vector<OptionSpec>& specs,
           const std::string& owner, bool with_option_flag = true);
  // The options given, checked against `specs` (unknown keys, types).
  Result<nlohmann::json> ToJson(const std::vector<OptionSpec>& specs,
                                const std::string& owner) const;
  // The same, but only the options given (not completed with defaults).
  Result<nlohmann::json> GivenJson(const std::vector<OptionSpec>& specs,
                                   const std::string& owner) const;

 private:
  struct Flag {
    const OptionSpec* spec;
    CLI::Option* option;
    std::string text;
    bool value = false;
  };
  std::deque<Flag> flags_;
  std::vector<std::string> options_;  // --option key=value
};

// One line per option of a plugin: "    --flag (type, default D): help".
void OptionsText(const std::vector<OptionSpec>& specs, const std::string& owner,
                 bool layout, std::ostream& out);

// `--where COLUMN=VALUE` (repeatable) on `cmd`, into *specs.
void AddWhereFlag(CLI::App* cmd, std::vector<std::string>* specs);
// The conditions of --where (row_filter.h).
Result<std::vector<RowCondition>> ParseWhere(
    const std::vector<std::string>& specs);

// Which model (fit, compare) or layout (simulate) the command line names,
// read before parsing so that its flags can be added: the value of
// --model / --model=NAME, or `fallback`.
std::string ModelNamed(int argc, char** argv, const std::string& fallback);

// The model the command line names (--model, else the registry's default)
// with its options added to `cmd` as flags (after the command's own, which
// keep their names); returns the model's name.
std::string AddNamedModelFlags(CLI::App* cmd, int argc, char** argv,
                               const Registry& registry, PluginFlags* flags);
// The first word after "simulate" that is a registered layout, or "".
std::string LayoutNamed(int argc, char** argv, const Registry& registry);

}  // namespace macrocal::cli

#endif  // MACROCAL_APPS_CLI_COMMON_H_
