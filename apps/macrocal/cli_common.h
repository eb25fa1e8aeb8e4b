// Shared pieces of the macrocal subcommands: exit codes, error printing,
// model options from flags, loading observations.
#ifndef MACROCAL_APPS_CLI_COMMON_H_
#define MACROCAL_APPS_CLI_COMMON_H_

#include <CLI/CLI.hpp>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "macrocal/csv_table.h"
#include "macrocal/model.h"
#include "macrocal/observations.h"
#include "macrocal/status.h"

namespace macrocal::cli {

// 0 success; 2 bad usage or bad input; 1 a fit or write that failed.
int ExitCode(const Status& status);
// Prints "macrocal <command>: error: <message>" to stderr; returns the code.
int Fail(const std::string& command, const Status& status);

// Model flags shared by fit and compare.
struct ModelFlags {
  std::string model = "tof";
  std::string unit = "m";
  bool tie_tx_rx = false;
  bool fixed_gain = false;
  std::vector<std::string> options;  // extra key=value
  void Add(CLI::App* app);
  Result<nlohmann::json> ToJson() const;
};

Result<std::unique_ptr<Model>> CreateModel(const std::string& name,
                                           const nlohmann::json& options);

struct LoadedObservations {
  CsvTable table;
  PairObservations observations;
};
// require_reference: the known-answer column must be there. ignore_reference:
// do not read it (nor weights) at all, as `apply` needs neither.
Result<LoadedObservations> LoadObservations(const std::string& path,
                                            const Model& model,
                                            bool require_reference,
                                            bool ignore_reference = false);

}  // namespace macrocal::cli

#endif  // MACROCAL_APPS_CLI_COMMON_H_
