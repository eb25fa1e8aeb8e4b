// macrocal apply: calibrate readings with a parameter file; every input
// column is kept and a column `calibrated` is added.
#include <cmath>
#include <iostream>
#include <memory>

#include "cli_common.h"
#include "commands.h"
#include "macrocal/atomic_file.h"
#include "macrocal/parameter_file.h"

namespace macrocal::cli {
namespace {

struct ApplyArgs {
  std::string params;
  std::string input;
  std::string output = "-";
  std::string column = "calibrated";
};

int RunApply(const ApplyArgs& args) {
  const char* cmd = "apply";
  Result<ParameterFile> file = ReadParameterFile(args.params);
  if (!file.ok()) return Fail(cmd, file.status());
  Result<std::unique_ptr<Model>> model =
      CreateModel(file->model, file->model_options);
  if (!model.ok()) return Fail(cmd, model.status());
  if (Status s = CheckParameterFile(*file, **model, args.params); !s.ok()) {
    return Fail(cmd, s);
  }
  Result<LoadedObservations> loaded =
      LoadObservations(args.input, **model, /*require_reference=*/false,
                       /*ignore_reference=*/true);
  if (!loaded.ok()) return Fail(cmd, loaded.status());
  const CsvTable& table = loaded->table;
  if (table.ColumnIndex(args.column) >= 0) {
    return Fail(cmd, InvalidInput(table.name() +
                                  ":1: the input already has a "
                                  "column '" +
                                  args.column +
                                  "' (choose another name with --column)"));
  }
  std::vector<std::string> missing;
  const ParameterValues values =
      MapParameters(*file, loaded->observations, &missing);
  const std::vector<double> calibrated =
      (*model)->Calibrate(loaded->observations, values);
  std::string out;
  out.reserve(static_cast<size_t>(table.num_rows()) * 48);
  out += table.RawHeader();
  out += ',';
  out += CsvEscape(args.column);
  out += '\n';
  int64_t empty = 0;
  for (int64_t r = 0; r < table.num_rows(); ++r) {
    out += table.RawRow(r);
    out += ',';
    if (std::isfinite(calibrated[r])) {
      out += FormatDouble(calibrated[r]);
    } else {
      ++empty;
    }
    out += '\n';
  }
  if (Status s = WriteFileAtomically(args.output, out); !s.ok()) {
    return Fail(cmd, s);
  }
  if (!missing.empty()) {
    std::string list;
    for (size_t i = 0; i < missing.size() && i < 10; ++i) {
      list += (i ? ", " : "") + missing[i];
    }
    if (missing.size() > 10) list += ", ...";
    std::cerr << "macrocal apply: warning: " << missing.size()
              << " device(s) are not in " << args.params << " (" << list
              << "); their rows are left uncalibrated\n";
  }
  if (empty > 0) {
    std::cerr << "macrocal apply: warning: " << empty << " of "
              << table.num_rows()
              << " rows have no calibrated value (a parameter they need is "
                 "unidentified, or their device is not in the parameter "
                 "file)\n";
  }
  return 0;
}

}  // namespace

void AddApplyCommand(CLI::App& app, Action* run) {
  auto args = std::make_shared<ApplyArgs>();
  CLI::App* cmd = app.add_subcommand(
      "apply", "calibrate readings with a parameter file from `fit`");
  cmd->add_option("--params", args->params, "parameter file (JSON)")
      ->required();
  cmd->add_option("input", args->input, "observations CSV")->required();
  cmd->add_option("-o,--output", args->output, "output CSV ('-' = stdout)")
      ->capture_default_str();
  cmd->add_option("--column", args->column, "name of the added column")
      ->capture_default_str();
  cmd->callback([args, run] { *run = [args] { return RunApply(*args); }; });
}

}  // namespace macrocal::cli
