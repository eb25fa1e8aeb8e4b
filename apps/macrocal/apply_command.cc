// macrocal apply: calibrate readings with a parameter file; every input
// column is kept and a column `calibrated` is added.
#include <cmath>
#include <iostream>
#include <memory>

#include "cli_common.h"
#include "commands.h"
#include "macrocal/atomic_file.h"
#include "macrocal/input_file.h"
#include "macrocal/number_format.h"
#include "macrocal/output_paths.h"
#include "macrocal/parameter_file.h"
#include "macrocal/uncalibrated_rows.h"

namespace macrocal::cli {
namespace {

struct ApplyArgs {
  std::string params;
  std::string input;
  std::string output = "-";
  std::string column = "calibrated";
};

// The first ten of `items`, comma-separated.
std::string FirstOf(const std::vector<std::string>& items) {
  std::string list;
  for (size_t i = 0; i < items.size() && i < 10; ++i) {
    list += (i ? ", " : "") + items[i];
  }
  if (items.size() > 10) list += ", ...";
  return list;
}

std::vector<bool> KnownDevices(const PairObservations& obs,
                               const std::vector<std::string>& missing) {
  std::vector<bool> known(static_cast<size_t>(obs.devices.size()), true);
  for (const std::string& name : missing) {
    const int32_t d = obs.devices.Find(name);
    if (d >= 0) known[static_cast<size_t>(d)] = false;
  }
  return known;
}

// "macrocal apply: warning: N<what>: lines a, b, ..." when `rows` is not
// empty; lines as in the input file (the first data row is line 2).
void Warn(const std::vector<int64_t>& rows, const std::string& what,
          const PairObservations& obs, const CsvTable& table) {
  if (rows.empty()) return;
  std::string lines;
  for (size_t i = 0; i < rows.size() && i < 10; ++i) {
    lines += (i ? ", " : "") +
             std::to_string(table.LineNumber(obs.input_row[rows[i]]));
  }
  if (rows.size() > 10) lines += ", ...";
  std::cerr << "macrocal apply: warning: " << rows.size() << what
            << (rows.size() == 1 ? ": line " : ": lines ") << lines << "\n";
}

int RunApply(const ApplyArgs& args) {
  const char* cmd = "apply";
  if (Status s =
          CheckOutputPaths({{"--params", args.params}, {"input", args.input}},
                           {{"-o", args.output}});
      !s.ok()) {
    return Fail(cmd, s);
  }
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
  const PairObservations& obs = loaded->observations;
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
  for (int64_t r = 0; r < table.num_rows(); ++r) {
    out += table.RawRow(r);
    out += ',';
    if (std::isfinite(calibrated[r])) out += FormatShortest(calibrated[r]);
    out += '\n';
  }
  if (Status s = WriteFileAtomically(args.output, out); !s.ok()) {
    return Fail(cmd, s);
  }
  const UncalibratedRows why =
      ExplainUncalibrated(**model, loaded->observations, values,
                          KnownDevices(obs, missing), calibrated);
  const std::string of = " of " + std::to_string(table.num_rows()) +
                         " rows have no calibrated value because ";
  const std::string params = InputName(args.params);
  Warn(why.device_unknown,
       of + "a device is not in " + params + " (" + FirstOf(missing) + ")", obs,
       table);
  Warn(why.parameter_unidentified,
       of + "a parameter they need is unidentified in " + params + " (" +
           FirstOf(why.unidentified_parameters) + ")",
       obs, table);
  Warn(why.not_finite,
       of + "the calibration function gives no finite value for the reading "
            "(the parameters are implausible for it)",
       obs, table);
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
