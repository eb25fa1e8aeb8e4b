// macrocal compare: the paper's table of methods for any data set.
#include <cstdio>
#include <iostream>
#include <memory>
#include <sstream>

#include "cli_common.h"
#include "clock_commands.h"
#include "commands.h"
#include "macrocal/atomic_file.h"
#include "macrocal/comparison.h"
#include "macrocal/number_format.h"
#include "macrocal/output_paths.h"
#include "macrocal/repeated_observations.h"

namespace macrocal::cli {
namespace {

struct CompareArgs {
  ModelFlags model;
  std::string aggregate = "none";
  std::vector<std::string> methods;
  std::string gauge = "sum-to-zero";
  int folds = 5;
  uint64_t seed = 1;
  std::string input;
  std::string output = "-";
  std::string format = "text";
  std::string reference;
  std::string reference_receiver;
  std::string loss = "squared";
};

nlohmann::ordered_json SummaryJson(const ErrorSummary& s) {
  return {{"avg_rel_error", s.avg_rel_error},
          {"rmse", s.rmse},
          {"max_abs_error", s.max_abs_error},
          {"median_abs_error", s.median_abs_error},
          {"evaluated", s.evaluated},
          {"total", s.total},
          {"coverage", s.coverage()}};
}

std::string Percent(double v) { return FormatFixed(100 * v, 1) + " %"; }

int RunCompare(const CompareArgs& args) {
  const char* cmd = "compare";
  if (Status s =
          CheckOutputPaths({{"input", args.input}}, {{"-o", args.output}});
      !s.ok()) {
    return Fail(cmd, s);
  }
  Result<nlohmann::json> options = args.model.ToJson();
  if (!options.ok()) return Fail(cmd, options.status());
  if (args.model.model == "clock") {  // receptions, held-out broadcasts
    if (args.folds != 5 || !args.reference_receiver.empty() ||
        args.aggregate != "none") {
      return Fail(cmd, InvalidArgument(
                           "--folds, --reference-receiver and --aggregate are "
                           "not available for --model clock (half of the "
                           "events are held out; --seed chooses which)"));
    }
    ClockRunArgs c;
    c.model_options = *options;
    c.strategies = args.methods;
    c.gauge = args.gauge;
    c.reference = args.reference;
    c.loss = args.loss;
    c.input = args.input;
    c.output = args.output;
    c.format = args.format;
    c.seed = args.seed;
    return RunClockCompare(c);
  }
  Result<std::unique_ptr<Model>> model =
      CreateModel(args.model.model, *options);
  if (!model.ok()) return Fail(cmd, model.status());
  ComparisonOptions copt;
  if (!args.methods.empty()) {
    copt.methods.clear();
    for (const std::string& name : args.methods) {
      Result<Method> m = ParseMethod(name);
      if (!m.ok()) return Fail(cmd, m.status());
      copt.methods.push_back(*m);
    }
  }
  Result<GaugePolicy> gauge = ParseGaugePolicy(args.gauge);
  if (!gauge.ok()) return Fail(cmd, gauge.status());
  copt.calibration.gauge = *gauge;
  copt.calibration.reference = args.reference;
  copt.calibration.reference_receiver = args.reference_receiver;
  Result<Loss> loss = ParseLoss(args.loss);
  if (!loss.ok()) return Fail(cmd, loss.status());
  copt.calibration.loss = *loss;
  if (args.folds == 1 || args.folds < 0) {
    return Fail(cmd, InvalidArgument("--folds must be 0 (no held-out "
                                     "evaluation) or at least 2"));
  }
  copt.folds = args.folds;
  copt.seed = args.seed;
  if (args.format != "text" && args.format != "json") {
    return Fail(cmd, InvalidArgument("--format must be text or json"));
  }
  Result<LoadedObservations> loaded =
      LoadObservations(args.input, **model, /*require_reference=*/true);
  if (!loaded.ok()) return Fail(cmd, loaded.status());
  Result<Aggregation> aggregation = ParseAggregation(args.aggregate);
  if (!aggregation.ok()) return Fail(cmd, aggregation.status());
  const int64_t input_rows = loaded->observations.size();
  if (*aggregation != Aggregation::kNone) {
    loaded->observations =
        AggregateRepeatedObservations(loaded->observations, *aggregation)
            .observations;
  }
  const PairObservations& obs = loaded->observations;
  Result<std::vector<MethodComparison>> rows =
      CompareMethods(**model, obs, copt);
  if (!rows.ok()) return Fail(cmd, rows.status());
  const std::string unit = (*model)->calibrated_unit();
  std::string content;
  if (args.format == "json") {
    nlohmann::ordered_json methods = nlohmann::ordered_json::object();
    for (const MethodComparison& r : *rows) {
      nlohmann::ordered_json m;
      if (!r.ok) {
        m["error"] = r.message;
      } else {
        m["train"] = SummaryJson(r.train);
        if (copt.folds >= 2) {
          m["heldout"] = SummaryJson(r.heldout);
          m["failed_folds"] = r.failed_folds;
        }
      }
      methods[ToString(r.method)] = std::move(m);
    }
    nlohmann::ordered_json j = {
        {"input", args.input},
        {"model",
         {{"name", (*model)->name()}, {"options", (*model)->options()}}},
        {"observations", obs.size()},
        {"input_rows", input_rows},
        {"aggregate", ToString(*aggregation)},
        {"devices", obs.devices.size()},
        {"folds", copt.folds},
        {"seed", copt.seed},
        {"loss", ToString(copt.calibration.loss)},
        {"gauge", ToString(copt.calibration.gauge)},
        {"unit", unit},
        {"methods", std::move(methods)}};
    content = j.dump(2, ' ', false,
                     nlohmann::ordered_json::error_handler_t::replace) +
              "\n";
  } else {
    std::ostringstream out;
    out << args.input << ": " << obs.size() << " observations";
    if (*aggregation != Aggregation::kNone) {
      out << " (" << ToString(*aggregation) << " of each pair's repeats, "
          << input_rows << " rows)";
    }
    out << ", " << obs.devices.size() << " devices, model " << (*model)->name()
        << " (" << unit << ")\n";
    out << "error of the calibrated distance against the truth; train = "
           "fitted and evaluated on all data (the paper's protocol)";
    if (copt.folds >= 2) {
      out << ", held-out = " << copt.folds
          << "-fold over transmitter-receiver pairs (seed " << copt.seed << ")";
    }
    out << "\n\n";
    char line[512];
    std::snprintf(line, sizeof(line), "%-10s %12s %10s %10s", "method",
                  "avg rel err", "RMSE", "max err");
    out << line;
    if (copt.folds >= 2) {
      std::snprintf(line, sizeof(line), "   | %12s %10s %10s %9s",
                    "held-out avg", "RMSE", "max err", "coverage");
      out << line;
    }
    out << "\n";
    for (const MethodComparison& r : *rows) {
      if (!r.ok) {
        out << ToString(r.method) << ": failed: " << r.message << "\n";
        continue;
      }
      std::snprintf(line, sizeof(line), "%-10s %12s %10s %10s",
                    ToString(r.method), Percent(r.train.avg_rel_error).c_str(),
                    FormatSignificant(r.train.rmse, 4).c_str(),
                    FormatSignificant(r.train.max_abs_error, 4).c_str());
      out << line;
      if (copt.folds >= 2) {
        std::snprintf(line, sizeof(line), "   | %12s %10s %10s %9s",
                      Percent(r.heldout.avg_rel_error).c_str(),
                      FormatSignificant(r.heldout.rmse, 4).c_str(),
                      FormatSignificant(r.heldout.max_abs_error, 4).c_str(),
                      Percent(r.heldout.coverage()).c_str());
        out << line;
      }
      if (r.failed_folds > 0) {
        out << "   (" << r.failed_folds << " fold(s) could not be fitted)";
      }
      if (r.train.coverage() < 1.0) {
        out << "   (train coverage " << Percent(r.train.coverage()) << ")";
      }
      out << "\n";
    }
    out << "\nRMSE and max err in " << unit << ".\n";
    content = out.str();
  }
  if (Status s = WriteFileAtomically(args.output, content); !s.ok()) {
    return Fail(cmd, s);
  }
  return 0;
}

}  // namespace

void AddCompareCommand(CLI::App& app, Action* run) {
  auto args = std::make_shared<CompareArgs>();
  CLI::App* cmd = app.add_subcommand(
      "compare",
      "the paper's comparison of methods: error on the data fitted and on "
      "held-out pairs");
  args->model.Add(cmd);
  cmd->add_option("--methods", args->methods,
                  "methods to compare (default: none uniform iterative mean "
                  "joint; clock: reference,joint)")
      ->delimiter(',')
      ->allow_extra_args(false)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  cmd->add_option("--reference", args->reference,
                  "gauge reference; iterative: reference transmitter");
  cmd->add_option("--reference-receiver", args->reference_receiver,
                  "iterative: reference receiver");
  cmd->add_option("--loss", args->loss,
                  "squared, huber, cauchy or tukey (robust fits by IRLS)")
      ->capture_default_str();
  cmd->add_option("--gauge", args->gauge, "reference or sum-to-zero")
      ->capture_default_str();
  cmd->add_option("--folds", args->folds,
                  "k for k-fold held-out evaluation over pairs (0: none)")
      ->capture_default_str();
  cmd->add_option("--seed", args->seed, "seed of the fold assignment")
      ->capture_default_str();
  cmd->add_option("--aggregate", args->aggregate,
                  "repeated measurements: none, mean or median per directed "
                  "pair and known answer")
      ->capture_default_str();
  cmd->add_option("input", args->input, "observations CSV with truth")
      ->required();
  cmd->add_option("-o,--output", args->output, "output file ('-' = stdout)")
      ->capture_default_str();
  cmd->add_option("--format", args->format, "text or json")
      ->capture_default_str();
  cmd->callback([args, run] { *run = [args] { return RunCompare(*args); }; });
}

}  // namespace macrocal::cli
