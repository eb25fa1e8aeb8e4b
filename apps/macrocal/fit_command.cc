// macrocal fit: estimate every device's parameters and write them out.
#include <chrono>
#include <iostream>
#include <memory>

#include "cli_common.h"
#include "commands.h"
#include "constraint_flags.h"
#include "fault_flags.h"
#include "macrocal/atomic_file.h"
#include "macrocal/faults.h"
#include "macrocal/fit_report.h"
#include "macrocal/fit_request.h"
#include "macrocal/number_format.h"
#include "macrocal/output_paths.h"
#include "progress_line.h"

namespace macrocal::cli {
namespace {

struct FitArgs {
  const Registry* registry = nullptr;
  std::string model;  // empty: the registry's default model
  PluginFlags model_flags;
  std::string method;
  std::string gauge = "sum-to-zero";
  std::string reference;
  std::string reference_receiver;
  std::string input;
  std::vector<std::string> where;
  std::string output = "-";
  std::string format = "auto";
  std::string loss = "squared";
  double loss_tuning = 0;
  std::string residuals;
  std::string positions;
  std::string positions_out;
  std::string aggregate = "none";
  ConstraintFlags constraints;
  bool exclude_faults = false;
  bool strict = false;
  FaultFlags faults;
  bool timings = false;
  ProgressFlags progress;
};

int RunFit(const FitArgs& args) {
  const char* cmd = "fit";
  const ConstraintSources& c = args.constraints.sources;
  if (Status s = CheckOutputPaths({{"input", args.input},
                                   {"--hold-file", c.hold_file},
                                   {"--prior-file", c.prior_file},
                                   {"--anchors", c.anchors},
                                   {"--positions", args.positions}},
                                  {{"-o", args.output},
                                   {"--residuals", args.residuals},
                                   {"--positions-out", args.positions_out}});
      !s.ok()) {
    return Fail(cmd, s);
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
  Result<std::vector<RowCondition>> where = ParseWhere(args.where);
  if (!where.ok()) return Fail(cmd, where.status());
  request.where = *where;
  CalibrationOptions& copt = request.calibration;
  if (!args.method.empty()) {
    Result<Method> method = ParseMethod(args.method);
    if (!method.ok()) return Fail(cmd, method.status());
    copt.method = *method;
    request.method_given = true;
  }
  Result<GaugePolicy> gauge = ParseGaugePolicy(args.gauge);
  if (!gauge.ok()) return Fail(cmd, gauge.status());
  copt.gauge = *gauge;
  copt.reference = args.reference;
  copt.reference_receiver = args.reference_receiver;
  copt.strict = args.strict;
  Result<Loss> loss = ParseLoss(args.loss);
  if (!loss.ok()) return Fail(cmd, loss.status());
  copt.loss = *loss;
  copt.loss_tuning = args.loss_tuning;
  if (Status s = args.constraints.Apply(&copt); !s.ok()) return Fail(cmd, s);
  request.constraints = c;
  Result<Aggregation> aggregation = ParseAggregation(args.aggregate);
  if (!aggregation.ok()) return Fail(cmd, aggregation.status());
  request.aggregate = *aggregation;
  if (args.exclude_faults) request.exclude_faults = args.faults.options;
  request.keep_input_rows = !args.residuals.empty();
  request.positions = args.positions;
  if (!args.positions_out.empty() && args.positions.empty()) {
    return Fail(
        cmd,
        InvalidArgument(
            "--positions-out needs --positions: it writes the positions that a "
            "fit with --positions estimates"));
  }
  if (*aggregation != Aggregation::kNone && !args.residuals.empty()) {
    return Fail(cmd, InvalidArgument("--residuals lists input rows; it cannot "
                                     "be combined with --aggregate"));
  }
  std::string format = args.format;
  if (format == "auto") {
    const std::string& o = args.output;
    format = o == "-"                                              ? "text"
             : (o.size() >= 4 && o.substr(o.size() - 4) == ".csv") ? "csv"
                                                                   : "json";
  }
  if (format != "text" && format != "json" && format != "csv") {
    return Fail(cmd, InvalidArgument("--format must be text, json or csv"));
  }
  std::unique_ptr<ProgressLine> progress = args.progress.MakeSink();
  request.progress = progress.get();
  Result<FitOutcome> fit = Fit(*args.registry, request);
  progress.reset();  // ends the progress line
  if (!fit.ok()) return Fail(cmd, fit.status());
  const auto report_start = std::chrono::steady_clock::now();
  std::string content;
  if (format == "json") {
    content = FitParametersJsonText(*fit);
  } else if (format == "csv") {
    content = FitParametersCsv(*fit);
  } else {
    content = FitReportText(*fit);
  }
  if (!args.residuals.empty()) {
    Result<std::string> residuals = FitResidualsCsv(*fit);
    if (!residuals.ok()) return Fail(cmd, residuals.status());
    if (Status s = WriteFileAtomically(args.residuals, *residuals); !s.ok()) {
      return Fail(cmd, s);
    }
  }
  if (!args.positions_out.empty()) {
    if (Status s = WriteFileAtomically(
            args.positions_out,
            PositionsCsv(*fit->positions, fit->data.devices()));
        !s.ok()) {
      return Fail(cmd, s);
    }
  }
  const auto write_start = std::chrono::steady_clock::now();
  if (Status s = WriteFileAtomically(args.output, content); !s.ok()) {
    return Fail(cmd, s);
  }
  if (args.timings) {
    const auto now = std::chrono::steady_clock::now();
    std::cerr << FitTimingsText(
        *fit, std::chrono::duration<double>(write_start - report_start).count(),
        std::chrono::duration<double>(now - write_start).count());
  }
  if (args.output != "-") {
    const bool events = fit->model.kind() == ObservationKind::kEvents;
    std::cerr << "macrocal fit: " << ToString(fit->result.method) << " on "
              << fit->data.size()
              << (events ? " readings, " : " observations, ")
              << fit->data.devices().size() << " "
              << (events ? fit->model.roles().front() + "s" : "devices")
              << "; RMS residual "
              << FormatShortest(fit->result.statistics.rms_residual) << " "
              << fit->model.residual_unit() << " -> " << args.output << "\n";
    if (fit->faults) {
      std::cerr << "macrocal fit: " << ExcludedFaultsSummary(*fit->faults)
                << "\n";
    }
    for (const std::string& note : fit->result.notes) {
      std::cerr << "macrocal fit: note: " << note << "\n";
    }
  }
  return 0;
}

}  // namespace

void AddFitCommand(CLI::App& app, const CommandLine& line, Action* run) {
  auto args = std::make_shared<FitArgs>();
  args->registry = line.registry;
  args->model = line.registry->default_model();
  CLI::App* cmd = app.add_subcommand(
      "fit", "estimate every device's calibration parameters");
  cmd->add_option("--model", args->model,
                  "the model (macrocal models lists them; --model NAME --help "
                  "shows its options)")
      ->capture_default_str();
  cmd->add_option("--method", args->method,
                  "none, uniform, iterative, mean, joint or auto (pair "
                  "models); "
                  "none, reference or joint (event models); default: joint");
  cmd->add_option("--gauge", args->gauge, "reference or sum-to-zero")
      ->capture_default_str();
  cmd->add_option("--reference", args->reference,
                  "gauge reference device; iterative: reference transmitter");
  cmd->add_option("--reference-receiver", args->reference_receiver,
                  "iterative: reference receiver");
  cmd->add_option("input", args->input, "observations CSV ('-' = stdin)")
      ->required();
  AddWhereFlag(cmd, &args->where);
  cmd->add_option("-o,--output", args->output, "output file ('-' = stdout)")
      ->capture_default_str();
  cmd->add_option("--format", args->format,
                  "text, json or csv (auto: text on stdout, else by extension, "
                  "json by default)")
      ->capture_default_str();
  cmd->add_option("--loss", args->loss,
                  "squared, huber, cauchy or tukey (robust fits by IRLS)")
      ->capture_default_str();
  cmd->add_option("--loss-tuning", args->loss_tuning,
                  "tuning constant in robust-scale units (0: 1.345 huber, "
                  "2.385 cauchy, 4.685 tukey)")
      ->capture_default_str();
  args->progress.Add(cmd);
  cmd->add_option("--residuals", args->residuals,
                  "also write every input row with its residual (and robust "
                  "weight) (CSV)");
  cmd->add_option("--aggregate", args->aggregate,
                  "repeated measurements (pair models): none (every row is an "
                  "independent observation), mean or median (one observation "
                  "per directed pair and known answer)")
      ->capture_default_str();
  cmd->add_flag("--strict", args->strict,
                "fail when the observations do not determine part of the "
                "network beyond the declared gauge (a weak corner), instead "
                "of fitting the rest and reporting its parameters "
                "unidentified");
  args->constraints.Add(cmd);
  cmd->add_option("--positions", args->positions,
                  "joint localisation and calibration: CSV device,x,y[,z] of "
                  "the devices whose positions are known (anchors, in the "
                  "unit of the truth); the others' positions are estimated "
                  "with the calibration and the truth column is not used "
                  "(joint method; models whose truth is a distance)");
  cmd->add_option("--positions-out", args->positions_out,
                  "with --positions: write every device's position and σ "
                  "(CSV device,x,y[,z],sigma_x,sigma_y[,sigma_z],status)");
  CLI::Option* exclude = cmd->add_flag(
      "--exclude-faults", args->exclude_faults,
      "detect faults first (as `faults` does, same options; no priors, no "
      "--aggregate) and fit without the readings excluded; the parameter "
      "file lists them");
  args->faults.Add(cmd, exclude);
  cmd->add_flag("--timings", args->timings,
                "print the wall time of each step (read, fit: assemble, "
                "factor or set up, solve; report, write) on stderr");
  // The model's own flags last: the command's flags keep their names.
  args->model = AddNamedModelFlags(cmd, line.argc, line.argv, *line.registry,
                                   &args->model_flags);
  cmd->callback([args, run] { *run = [args] { return RunFit(*args); }; });
}

}  // namespace macrocal::cli
