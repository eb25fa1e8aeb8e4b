// macrocal apply: calibrate readings with a parameter file; every input
// column is kept and a column `calibrated` is added.
#include <iostream>
#include <memory>

#include "cli_common.h"
#include "commands.h"
#include "macrocal/apply_request.h"
#include "macrocal/atomic_file.h"
#include "macrocal/output_paths.h"
#include "progress_line.h"

namespace macrocal::cli {
namespace {

struct ApplyArgs {
  const Registry* registry = nullptr;
  ApplyRequest request;
  std::vector<std::string> where;
  std::string output = "-";
  ProgressFlags progress;
};

int RunApply(const ApplyArgs& args) {
  const char* cmd = "apply";
  if (Status s = CheckOutputPaths(
          {{"--params", args.request.params}, {"input", args.request.input}},
          {{"-o", args.output}});
      !s.ok()) {
    return Fail(cmd, s);
  }
  if (args.request.params == "-" && args.request.input == "-") {
    return Fail(cmd, InvalidArgument("--params and the input cannot both be "
                                     "standard input ('-')"));
  }
  std::unique_ptr<ProgressLine> progress = args.progress.MakeSink();
  ApplyRequest request = args.request;
  Result<std::vector<RowCondition>> where = ParseWhere(args.where);
  if (!where.ok()) return Fail(cmd, where.status());
  request.where = *where;
  request.progress = progress.get();
  Result<ApplyOutcome> applied = Apply(*args.registry, request);
  progress.reset();  // ends the progress line
  if (!applied.ok()) return Fail(cmd, applied.status());
  if (Status s = WriteFileAtomically(args.output, applied->csv); !s.ok()) {
    return Fail(cmd, s);
  }
  for (const std::string& warning : applied->warnings) {
    std::cerr << "macrocal apply: warning: " << warning << "\n";
  }
  return 0;
}

}  // namespace

void AddApplyCommand(CLI::App& app, const CommandLine& line, Action* run) {
  auto args = std::make_shared<ApplyArgs>();
  args->registry = line.registry;
  CLI::App* cmd = app.add_subcommand(
      "apply", "calibrate readings with a parameter file from `fit`");
  cmd->add_option("--params", args->request.params,
                  "parameter file (JSON; '-' = stdin)")
      ->required();
  cmd->add_option("input", args->request.input,
                  "observations CSV ('-' = stdin)")
      ->required();
  cmd->add_option("-o,--output", args->output, "output CSV ('-' = stdout)")
      ->capture_default_str();
  AddWhereFlag(cmd, &args->where);
  cmd->add_option("--column", args->request.column, "name of the added column")
      ->capture_default_str();
  args->progress.Add(cmd);
  cmd->callback([args, run] { *run = [args] { return RunApply(*args); }; });
}

}  // namespace macrocal::cli
