// macrocal faults: flag the devices and readings that do not fit.
#include <iostream>
#include <memory>

#include "cli_common.h"
#include "commands.h"
#include "constraint_flags.h"
#include "fault_flags.h"
#include "macrocal/atomic_file.h"
#include "macrocal/faults.h"
#include "macrocal/output_paths.h"

namespace macrocal::cli {
namespace {

struct FaultsArgs {
  const Registry* registry = nullptr;
  std::string model;  // empty: the registry's default model
  PluginFlags model_flags;
  std::string input;
  std::string output = "-";
  std::string format = "text";
  FaultFlags faults;
  ConstraintFlags constraints;
};

int RunFaults(const FaultsArgs& args) {
  const char* cmd = "faults";
  const ConstraintSources& c = args.constraints.sources;
  if (Status s = CheckOutputPaths({{"input", args.input},
                                   {"--hold-file", c.hold_file},
                                   {"--prior-file", c.prior_file},
                                   {"--anchors", c.anchors}},
                                  {{"-o", args.output}});
      !s.ok()) {
    return Fail(cmd, s);
  }
  if (args.format != "text" && args.format != "json") {
    return Fail(cmd, InvalidArgument("--format must be text or json"));
  }
  Result<const ModelPlugin*> plugin = args.registry->Model(args.model);
  if (!plugin.ok()) return Fail(cmd, plugin.status());
  FitRequest request;
  request.model = args.model;
  Result<nlohmann::json> options =
      args.model_flags.ToJson((*plugin)->options, "model '" + args.model + "'");
  if (!options.ok()) return Fail(cmd, options.status());
  request.model_options = *options;
  request.input = args.input;
  if (Status s = args.constraints.Apply(&request.calibration); !s.ok()) {
    return Fail(cmd, s);
  }
  request.constraints = c;
  Result<FaultReport> report =
      DetectFaults(*args.registry, request, args.faults.options);
  if (!report.ok()) return Fail(cmd, report.status());
  const std::string content = args.format == "json" ? FaultReportJson(*report)
                                                    : FaultReportText(*report);
  if (Status s = WriteFileAtomically(args.output, content); !s.ok()) {
    return Fail(cmd, s);
  }
  return 0;
}

}  // namespace

void AddFaultsCommand(CLI::App& app, const CommandLine& line, Action* run) {
  auto args = std::make_shared<FaultsArgs>();
  args->registry = line.registry;
  args->model = line.registry->default_model();
  CLI::App* cmd = app.add_subcommand(
      "faults",
      "flag misbehaving devices and readings from the residuals of the joint "
      "fit (global chi-square test, w-tests, exclusion)");
  cmd->add_option("--model", args->model,
                  "the model (macrocal models lists them)")
      ->capture_default_str();
  cmd->add_option("input", args->input, "observations CSV ('-' = stdin)")
      ->required();
  cmd->add_option("-o,--output", args->output, "output file ('-' = stdout)")
      ->capture_default_str();
  cmd->add_option("--format", args->format, "text or json")
      ->capture_default_str();
  args->faults.Add(cmd);
  args->constraints.Add(cmd, /*estimates=*/false);
  args->model = AddNamedModelFlags(cmd, line.argc, line.argv, *line.registry,
                                   &args->model_flags);
  cmd->callback([args, run] { *run = [args] { return RunFaults(*args); }; });
}

}  // namespace macrocal::cli
