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
  std::vector<std::string> where;
  std::string output = "-";
  std::string format = "text";
  FaultFlags faults;
  ConstraintFlags constraints;
  std::string params;  // test against this calibration (no refit)
  bool sigma_from_data = false;
  CLI::Option* model_option = nullptr;
};

// The report, text or JSON, to -o; the exit code.
int WriteReport(const FaultsArgs& args, const Result<FaultReport>& report) {
  if (!report.ok()) return Fail("faults", report.status());
  const std::string content = args.format == "json" ? FaultReportJson(*report)
                                                    : FaultReportText(*report);
  if (Status s = WriteFileAtomically(args.output, content); !s.ok()) {
    return Fail("faults", s);
  }
  return 0;
}

// faults --params FILE: the readings against a calibration fitted before.
int RunAgainstCalibration(const FaultsArgs& args,
                          const nlohmann::json& model_options) {
  const char* cmd = "faults";
  const ConstraintSources& c = args.constraints.sources;
  if (!c.hold_specs.empty() || !c.hold_file.empty() || !c.anchors.empty() ||
      args.faults.max_rounds_option->count() > 0) {
    return Fail(cmd,
                InvalidArgument("--params tests against a calibration without "
                                "refitting: --hold, --hold-file, --anchors and "
                                "--max-rounds do not apply"));
  }
  if (args.sigma_from_data && args.constraints.sigma_from_weights) {
    return Fail(cmd,
                InvalidArgument("--sigma-from-data and "
                                "--sigma-from-weights exclude each other"));
  }
  CalibrationTestRequest request;
  request.params = args.params;
  request.input = args.input;
  Result<std::vector<RowCondition>> where = ParseWhere(args.where);
  if (!where.ok()) return Fail(cmd, where.status());
  request.where = *where;
  if (args.model_option->count() > 0) request.model = args.model;
  request.model_options = model_options;
  request.sigma = args.constraints.sigma_from_weights
                      ? NoiseScaleSource::kWeights
                  : args.sigma_from_data ? NoiseScaleSource::kData
                                         : NoiseScaleSource::kCalibration;
  Result<FaultReport> report =
      TestAgainstCalibration(*args.registry, request, args.faults.options);
  return WriteReport(args, report);
}

int RunFaults(const FaultsArgs& args) {
  const char* cmd = "faults";
  const ConstraintSources& c = args.constraints.sources;
  if (Status s = CheckOutputPaths({{"input", args.input},
                                   {"--params", args.params},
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
  if (!args.params.empty()) {
    Result<nlohmann::json> given = args.model_flags.GivenJson(
        (*plugin)->options, "model '" + args.model + "'");
    if (!given.ok()) return Fail(cmd, given.status());
    return RunAgainstCalibration(args, *given);
  }
  if (args.sigma_from_data) {
    return Fail(
        cmd, InvalidArgument("--sigma-from-data goes with --params (without it "
                             "sigma is estimated from the data unless "
                             "--sigma-from-weights)"));
  }
  request.model_options = *options;
  request.input = args.input;
  Result<std::vector<RowCondition>> where = ParseWhere(args.where);
  if (!where.ok()) return Fail(cmd, where.status());
  request.where = *where;
  if (Status s = args.constraints.Apply(&request.calibration); !s.ok()) {
    return Fail(cmd, s);
  }
  request.constraints = c;
  Result<FaultReport> report =
      DetectFaults(*args.registry, request, args.faults.options);
  return WriteReport(args, report);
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
  args->model_option =
      cmd->add_option("--model", args->model,
                      "the model (macrocal models lists them; with --params: "
                      "the file's)")
          ->capture_default_str();
  AddWhereFlag(cmd, &args->where);
  cmd->add_option("input", args->input, "observations CSV ('-' = stdin)")
      ->required();
  cmd->add_option("-o,--output", args->output, "output file ('-' = stdout)")
      ->capture_default_str();
  cmd->add_option("--format", args->format, "text or json")
      ->capture_default_str();
  args->faults.Add(cmd);
  cmd->add_option("--params", args->params,
                  "test the readings against this calibration (parameter "
                  "file from fit) without refitting");
  cmd->add_flag("--sigma-from-data", args->sigma_from_data,
                "with --params: estimate sigma robustly from the readings "
                "tested (default: the calibration fit's noise scale)");
  args->constraints.Add(cmd, /*estimates=*/false);
  args->model = AddNamedModelFlags(cmd, line.argc, line.argv, *line.registry,
                                   &args->model_flags);
  cmd->callback([args, run] { *run = [args] { return RunFaults(*args); }; });
}

}  // namespace macrocal::cli
