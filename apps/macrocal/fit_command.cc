// macrocal fit: estimate every device's parameters and write them out.
#include <algorithm>
#include <cmath>
#include <iostream>
#include <memory>
#include <sstream>

#include "cli_common.h"
#include "clock_commands.h"
#include "commands.h"
#include "constraint_flags.h"
#include "macrocal/atomic_file.h"
#include "macrocal/calibration.h"
#include "macrocal/fit_report.h"
#include "macrocal/number_format.h"
#include "macrocal/output_paths.h"
#include "macrocal/parameter_file.h"
#include "macrocal/repeated_observations.h"

namespace macrocal::cli {
namespace {

struct FitArgs {
  ModelFlags model;
  std::string method = "joint";
  std::string gauge = "sum-to-zero";
  std::string reference;
  std::string reference_receiver;
  std::string input;
  std::string output = "-";
  std::string format = "auto";
  std::string loss = "squared";
  double loss_tuning = 0;
  std::string residuals;
  std::string aggregate = "none";
  ConstraintFlags constraints;
};

int RunFit(const FitArgs& args) {
  const char* cmd = "fit";
  const ConstraintFlags& flags = args.constraints;
  if (Status s = CheckOutputPaths(
          {{"input", args.input},
           {"--hold-file", flags.hold_file},
           {"--prior-file", flags.prior_file},
           {"--anchors", flags.anchors}},
          {{"-o", args.output}, {"--residuals", args.residuals}});
      !s.ok()) {
    return Fail(cmd, s);
  }
  Result<nlohmann::json> options = args.model.ToJson();
  if (!options.ok()) return Fail(cmd, options.status());
  if (args.model.model == "clock") {  // receptions, not pairs
    if (!args.residuals.empty() || !args.reference_receiver.empty()) {
      return Fail(cmd, InvalidArgument("--residuals and --reference-receiver "
                                       "are not available for --model clock"));
    }
    // Refused rather than ignored: a hold the fit does not apply would be
    // reported with another value than the one asked for.
    const ConstraintFlags& k = args.constraints;
    if (!k.hold.empty() || !k.hold_file.empty() || !k.anchors.empty() ||
        !k.prior.empty() || !k.prior_file.empty() || k.uncertainty != "auto" ||
        k.sigma_from_weights || args.aggregate != "none" ||
        args.loss_tuning != 0) {
      return Fail(cmd, InvalidArgument(
                           "--hold, --hold-file, --anchors, --prior, "
                           "--prior-file, --uncertainty, --sigma-from-weights, "
                           "--aggregate and --loss-tuning are not available "
                           "for --model clock"));
    }
    ClockRunArgs c;
    c.model_options = *options;
    c.strategies = {args.method};
    c.gauge = args.gauge;
    c.reference = args.reference;
    c.loss = args.loss;
    c.input = args.input;
    c.output = args.output;
    c.format = args.format;
    return RunClockFit(c);
  }
  Result<std::unique_ptr<Model>> model =
      CreateModel(args.model.model, *options);
  if (!model.ok()) return Fail(cmd, model.status());
  Result<Method> method = ParseMethod(args.method);
  if (!method.ok()) return Fail(cmd, method.status());
  Result<GaugePolicy> gauge = ParseGaugePolicy(args.gauge);
  if (!gauge.ok()) return Fail(cmd, gauge.status());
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
  Result<Loss> loss = ParseLoss(args.loss);
  if (!loss.ok()) return Fail(cmd, loss.status());
  Result<LoadedObservations> loaded = LoadObservations(
      args.input, **model, /*require_reference=*/*method != Method::kNone);
  if (!loaded.ok()) return Fail(cmd, loaded.status());
  Result<Aggregation> aggregation = ParseAggregation(args.aggregate);
  if (!aggregation.ok()) return Fail(cmd, aggregation.status());
  if (*aggregation != Aggregation::kNone && !args.residuals.empty()) {
    return Fail(cmd, InvalidArgument("--residuals lists input rows; it cannot "
                                     "be combined with --aggregate"));
  }
  std::string aggregation_note;
  if (*aggregation != Aggregation::kNone) {
    AggregatedObservations grouped =
        AggregateRepeatedObservations(loaded->observations, *aggregation);
    std::vector<double> sd = grouped.within_sd;
    std::nth_element(sd.begin(), sd.begin() + sd.size() / 2, sd.end());
    aggregation_note =
        "--aggregate " + args.aggregate + ": " +
        std::to_string(loaded->observations.size()) + " rows became " +
        std::to_string(grouped.observations.size()) +
        " pair observations; median within-pair SD of the readings " +
        FormatSignificant(sd.empty() ? 0.0 : sd[sd.size() / 2], 4) +
        " (unit of " + (*model)->columns().value + ")";
    loaded->observations = std::move(grouped.observations);
  }
  const PairObservations& obs = loaded->observations;
  CalibrationOptions copt;
  copt.method = *method;
  copt.gauge = *gauge;
  copt.reference = args.reference;
  copt.reference_receiver = args.reference_receiver;
  copt.loss = *loss;
  copt.loss_tuning = args.loss_tuning;
  if (Status s = args.constraints.Apply(**model, obs, &copt); !s.ok()) {
    return Fail(cmd, s);
  }
  Result<CalibrationResult> result = Calibrate(**model, obs, copt);
  if (!result.ok()) return Fail(cmd, result.status());
  if (!aggregation_note.empty()) result->notes.push_back(aggregation_note);
  std::string content;
  if (format == "json") {
    content =
        ParametersToJson(**model, obs, *result)
            .dump(2, ' ', false, nlohmann::json::error_handler_t::replace) +
        "\n";
  } else if (format == "csv") {
    content = ParametersToCsv(**model, obs, *result);
  } else {
    content = FitReportText(**model, obs, *result);
  }
  if (!args.residuals.empty()) {
    // Every input column, then the residual and the robust weight.
    const CsvTable& table = loaded->table;
    std::string out(table.RawHeader());
    out += ",residual,robust_weight\n";
    for (int64_t r = 0; r < table.num_rows(); ++r) {
      out += table.RawRow(r);
      out += ',';
      if (std::isfinite(result->residual[r]))
        out += FormatShortest(result->residual[r]);
      out += ',';
      if (std::isfinite(result->robust_weight[r])) {
        out += FormatShortest(result->robust_weight[r]);
      }
      out += '\n';
    }
    if (Status s = WriteFileAtomically(args.residuals, out); !s.ok()) {
      return Fail(cmd, s);
    }
  }
  if (Status s = WriteFileAtomically(args.output, content); !s.ok()) {
    return Fail(cmd, s);
  }
  if (args.output != "-") {
    std::cerr << "macrocal fit: " << ToString(*method) << " on " << obs.size()
              << " observations, " << obs.devices.size() << " devices; RMS "
              << "residual " << FormatShortest(result->statistics.rms_residual)
              << " " << (*model)->residual_unit() << " -> " << args.output
              << "\n";
    for (const std::string& note : result->notes) {
      std::cerr << "macrocal fit: note: " << note << "\n";
    }
  }
  return 0;
}

}  // namespace

void AddFitCommand(CLI::App& app, Action* run) {
  auto args = std::make_shared<FitArgs>();
  CLI::App* cmd = app.add_subcommand(
      "fit", "estimate every device's calibration parameters");
  args->model.Add(cmd);
  cmd->add_option("--method", args->method,
                  "none, uniform, iterative, mean or joint; clock: reference "
                  "or joint")
      ->capture_default_str();
  cmd->add_option("--gauge", args->gauge, "reference or sum-to-zero")
      ->capture_default_str();
  cmd->add_option("--reference", args->reference,
                  "gauge reference device; iterative: reference transmitter");
  cmd->add_option("--reference-receiver", args->reference_receiver,
                  "iterative: reference receiver");
  cmd->add_option("input", args->input, "observations CSV")->required();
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
  cmd->add_option("--residuals", args->residuals,
                  "also write every input row with its residual and robust "
                  "weight (CSV)");
  cmd->add_option("--aggregate", args->aggregate,
                  "repeated measurements: none (every row is an independent "
                  "observation), mean or median (one observation per directed "
                  "pair and known answer)")
      ->capture_default_str();
  args->constraints.Add(cmd);
  cmd->callback([args, run] { *run = [args] { return RunFit(*args); }; });
}

}  // namespace macrocal::cli
