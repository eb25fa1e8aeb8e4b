// macrocal fit: estimate every device's parameters and write them out.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <sstream>

#include "cli_common.h"
#include "clock_commands.h"
#include "commands.h"
#include "constraint_flags.h"
#include "macrocal/atomic_file.h"
#include "macrocal/calibration.h"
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

std::string TextReport(const Model& model, const PairObservations& obs,
                       const CalibrationResult& r) {
  std::ostringstream out;
  const auto& specs = model.parameters();
  const FitStatistics& st = r.statistics;
  out << "method " << ToString(r.method) << ", model " << model.name() << ", "
      << obs.size() << " observations, " << obs.devices.size() << " devices\n";
  for (const std::string& stage : r.stages) out << "  stage: " << stage << "\n";
  out << "gauge " << ToString(r.gauge_policy) << ":";
  if (r.gauge.empty()) out << " none needed";
  out << "\n";
  for (const ComponentGauge& g : r.gauge) {
    out << "  component " << g.component << " (" << g.num_devices
        << " devices): rank " << g.rank << " of " << g.unknowns << " unknowns";
    if (g.held > 0) out << ", " << g.held << " held";
    if (g.unidentified > 0) out << ", " << g.unidentified << " unidentified";
    out << ";";
    if (g.directions.empty()) out << " no gauge freedom left";
    for (const auto& d : g.directions) out << " [" << d << "]";
    if (!g.pinned.empty()) {
      out << " fixed by";
      for (const auto& p : g.pinned) out << " " << p;
    } else if (!g.directions.empty()) {
      out << " fixed by " << ToString(r.gauge_policy);
    }
    for (const auto& d : g.determined) out << "; " << d;
    out << "\n";
  }
  char line[256];
  std::snprintf(line, sizeof(line),
                "fit: %lld unknowns, %lld gauge constraints, %lld degrees of "
                "freedom, RMS residual %.6g %s\n",
                static_cast<long long>(st.unknowns),
                static_cast<long long>(st.gauge_constraints),
                static_cast<long long>(st.degrees_of_freedom), st.rms_residual,
                model.residual_unit().c_str());
  out << line;
  std::snprintf(line, sizeof(line),
                "chi2 %.6g on %lld degrees of freedom (chi2/dof %.4g)\n",
                st.chi2, static_cast<long long>(st.degrees_of_freedom),
                st.reduced_chi2);
  out << line;
  if (st.irls_iterations > 0) {
    std::snprintf(line, sizeof(line),
                  "robust loss %s: %d reweighting iterations, robust scale "
                  "%.4g %s, %lld observations down-weighted below 0.5\n",
                  ToString(r.loss), st.irls_iterations, st.robust_scale,
                  model.residual_unit().c_str(),
                  static_cast<long long>(st.downweighted));
    out << line;
  }
  if (!st.backend.empty()) out << "solver: " << st.backend << "\n";
  if (r.uncertainty.available) {
    out << "uncertainty: value ± one standard error, " << r.uncertainty.scale
        << "\n";
  } else if (!r.uncertainty.skipped_because.empty()) {
    const std::string& why = r.uncertainty.skipped_because;
    out << "uncertainty: not computed: " << why
        << (why.find("limit") != std::string::npos
                ? " (--uncertainty on forces it)"
                : "")
        << "\n";
  }
  for (const std::string& note : r.notes) out << "note: " << note << "\n";
  out << "\ndevice";
  for (const auto& s : specs) out << "\t" << s.name << " [" << s.unit << "]";
  out << "\n";
  for (int32_t d = 0; d < obs.devices.size(); ++d) {
    out << obs.devices.name(d);
    for (size_t s = 0; s < specs.size(); ++s) {
      const int slot = static_cast<int>(s);
      const ParameterStatus status = r.values.status(d, slot);
      out << "\t";
      if (status == ParameterStatus::kUnidentified) {
        out << "unidentified";
        continue;
      }
      std::snprintf(line, sizeof(line), "%.6g", r.values.value(d, slot));
      out << line;
      const double sigma =
          r.uncertainty.available ? r.uncertainty.Sigma(d, slot) : NAN;
      if (sigma > 0) {
        std::snprintf(line, sizeof(line), " ± %.2g", sigma);
        out << line;
      }
      if (status != ParameterStatus::kEstimated)
        out << " (" << ToString(status) << ")";
    }
    out << "\n";
  }
  return out.str();
}

// Four significant digits, for notes.
std::string Sig(double v) {
  char b[32];
  std::snprintf(b, sizeof(b), "%.4g", v);
  return b;
}

int RunFit(const FitArgs& args) {
  const char* cmd = "fit";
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
  if (!args.residuals.empty() && args.residuals == args.output &&
      args.output != "-") {
    return Fail(cmd, InvalidArgument("--residuals and -o name the same file '" +
                                     args.output + "'"));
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
        Sig(sd.empty() ? 0.0 : sd[sd.size() / 2]) + " (unit of " +
        (*model)->columns().value + ")";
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
    content = TextReport(**model, obs, *result);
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
        out += FormatDouble(result->residual[r]);
      out += ',';
      if (std::isfinite(result->robust_weight[r])) {
        out += FormatDouble(result->robust_weight[r]);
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
              << "residual " << FormatDouble(result->statistics.rms_residual)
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
