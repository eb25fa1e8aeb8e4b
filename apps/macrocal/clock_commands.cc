#include "clock_commands.h"

#include <iostream>

#include "cli_common.h"
#include "clock/clock_comparison.h"
#include "clock/clock_report.h"
#include "macrocal/atomic_file.h"
#include "macrocal/output_paths.h"

namespace macrocal::cli {
namespace {

struct Loaded {
  clock::Receptions receptions;
  std::unique_ptr<clock::ClockModel> model;
};

Result<Loaded> Load(const ClockRunArgs& args) {
  Result<CsvTable> table = CsvTable::ReadFile(args.input);
  if (!table.ok()) return table.status();
  Result<clock::Receptions> r =
      clock::ReadClockReceptions(args.model_options, *table);
  if (!r.ok()) return r.status();
  Result<std::unique_ptr<clock::ClockModel>> model =
      clock::BuildClockModel(args.model_options, *r);
  if (!model.ok()) return model.status();
  return Loaded{std::move(r).value(), std::move(model).value()};
}

Result<clock::ClockFitOptions> FitOptions(const ClockRunArgs& args) {
  clock::ClockFitOptions o;
  Result<GaugePolicy> gauge = ParseGaugePolicy(args.gauge);
  if (!gauge.ok()) return gauge.status();
  o.gauge = *gauge;
  o.reference = args.reference;
  Result<Loss> loss = ParseLoss(args.loss);
  if (!loss.ok()) return loss.status();
  o.loss = *loss;
  return o;
}

// The one input and the one output of fit and compare.
Status CheckPaths(const ClockRunArgs& args) {
  return CheckOutputPaths({{"input", args.input}}, {{"-o", args.output}});
}

std::string Dump(const nlohmann::ordered_json& j) {
  return j.dump(2, ' ', false,
                nlohmann::ordered_json::error_handler_t::replace) +
         "\n";
}

}  // namespace

int RunClockFit(const ClockRunArgs& args) {
  const char* cmd = "fit";
  if (Status s = CheckPaths(args); !s.ok()) return Fail(cmd, s);
  Result<clock::ClockFitOptions> fo = FitOptions(args);
  if (!fo.ok()) return Fail(cmd, fo.status());
  const std::string strategy =
      args.strategies.empty() ? "joint" : args.strategies.front();
  Result<clock::Strategy> s = clock::ParseStrategy(strategy);
  if (!s.ok()) return Fail(cmd, s.status());
  fo->strategy = *s;
  std::string format = args.format;
  if (format == "auto") format = args.output == "-" ? "text" : "json";
  if (format != "text" && format != "json") {
    return Fail(cmd, InvalidArgument("--format must be text or json (clock)"));
  }
  Result<Loaded> loaded = Load(args);
  if (!loaded.ok()) return Fail(cmd, loaded.status());
  Result<std::vector<int64_t>> centres =
      loaded->model->CentresFor(loaded->receptions.receivers);
  if (!centres.ok()) return Fail(cmd, centres.status());
  const clock::ClockPairs pairs =
      clock::ReceptionsToPairs(loaded->receptions, *centres);
  Result<clock::ClockFit> fit = clock::FitClocks(*loaded->model, pairs, *fo);
  if (!fit.ok()) return Fail(cmd, fit.status());
  const std::string content =
      format == "json"
          ? Dump(clock::FitJson(*loaded->model, loaded->receptions, *fit))
          : clock::FitText(*loaded->model, loaded->receptions, *fit);
  if (Status w = WriteFileAtomically(args.output, content); !w.ok()) {
    return Fail(cmd, w);
  }
  return 0;
}

int RunClockCompare(const ClockRunArgs& args) {
  const char* cmd = "compare";
  if (Status s = CheckPaths(args); !s.ok()) return Fail(cmd, s);
  Result<clock::ClockFitOptions> fo = FitOptions(args);
  if (!fo.ok()) return Fail(cmd, fo.status());
  clock::ClockComparisonOptions co;
  co.fit = *fo;
  co.seed = args.seed;
  co.train_fraction = args.train_fraction;
  if (!args.strategies.empty()) {
    co.strategies.clear();
    for (const std::string& name : args.strategies) {
      Result<clock::Strategy> s = clock::ParseStrategy(name);
      if (!s.ok()) return Fail(cmd, s.status());
      co.strategies.push_back(*s);
    }
  }
  if (args.format != "text" && args.format != "json" && args.format != "auto") {
    return Fail(cmd, InvalidArgument("--format must be text or json"));
  }
  Result<Loaded> loaded = Load(args);
  if (!loaded.ok()) return Fail(cmd, loaded.status());
  Result<clock::ClockComparison> c =
      clock::CompareClockStrategies(*loaded->model, loaded->receptions, co);
  if (!c.ok()) return Fail(cmd, c.status());
  const std::string content =
      args.format == "json"
          ? Dump(clock::ComparisonJson(*loaded->model, loaded->receptions, *c,
                                       co))
          : clock::ComparisonText(*loaded->model, loaded->receptions, *c, co);
  if (Status w = WriteFileAtomically(args.output, content); !w.ok()) {
    return Fail(cmd, w);
  }
  return 0;
}

int RunClockSimulate(const clock::ClockSimulationOptions& options,
                     const std::string& output, const std::string& truth) {
  if (Status s =
          CheckOutputPaths({}, {{"-o", output}, {"--truth-params", truth}});
      !s.ok()) {
    return Fail("simulate", s);
  }
  Result<clock::ClockSimulation> sim = clock::SimulateClocks(options);
  if (!sim.ok()) return Fail("simulate", sim.status());
  if (!truth.empty()) {
    if (Status s = WriteFileAtomically(truth, clock::TrueClocksJson(*sim));
        !s.ok()) {
      return Fail("simulate", s);
    }
  }
  if (Status s = WriteFileAtomically(output, clock::SimulationToCsv(*sim));
      !s.ok()) {
    return Fail("simulate", s);
  }
  if (output != "-") {
    std::cerr << "macrocal simulate: " << options.clocks << " clocks, "
              << sim->receptions.num_events() << " broadcasts, "
              << sim->receptions.size() << " receptions -> " << output << "\n";
  }
  return 0;
}

}  // namespace macrocal::cli
