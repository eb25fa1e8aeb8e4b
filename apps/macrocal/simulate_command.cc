// macrocal simulate LAYOUT: seeded test networks of the registered layouts
// (the TOF testbeds calamari, grid and random, in cm; clock networks, ns;
// ...): observations in the model's input format, and optionally the true
// parameters.
#include <iostream>
#include <memory>

#include "cli_common.h"
#include "commands.h"
#include "macrocal/atomic_file.h"
#include "macrocal/fault_injection.h"
#include "macrocal/output_paths.h"
#include "macrocal/simulate_request.h"

namespace macrocal::cli {
namespace {

struct SimulateArgs {
  const Registry* registry = nullptr;
  std::string layout;
  std::string output = "-";
  std::string truth_params;
  std::string positions_out;
  PluginFlags layout_flags;
  PluginFlags fault_flags;
};

int RunSimulate(const SimulateArgs& args) {
  const char* cmd = "simulate";
  if (Status s =
          CheckOutputPaths({}, {{"-o", args.output},
                                {"--truth-params", args.truth_params},
                                {"--positions-out", args.positions_out}});
      !s.ok()) {
    return Fail(cmd, s);
  }
  Result<const SimulatorPlugin*> plugin = args.registry->Simulator(args.layout);
  if (!plugin.ok()) return Fail(cmd, plugin.status());
  Result<nlohmann::json> options =
      args.layout_flags.ToJson((*plugin)->options, "simulate " + args.layout);
  if (!options.ok()) return Fail(cmd, options.status());
  Result<nlohmann::json> faults =
      args.fault_flags.GivenJson(FaultInjectionOptions(), "fault injection");
  if (!faults.ok()) return Fail(cmd, faults.status());
  Result<Simulated> sim =
      Simulate(*args.registry, args.layout, *options, *faults);
  if (!sim.ok()) return Fail(cmd, sim.status());
  if (!args.positions_out.empty() && sim->positions_csv.empty()) {
    return Fail(cmd, InvalidArgument("layout '" + args.layout +
                                     "' places no devices at positions"));
  }
  if (!args.truth_params.empty()) {
    Status s = WriteFileAtomically(
        args.truth_params,
        sim->truth.dump(2, ' ', false,
                        nlohmann::json::error_handler_t::replace) +
            "\n");
    if (!s.ok()) return Fail(cmd, s);
  }
  if (!args.positions_out.empty()) {
    if (Status s = WriteFileAtomically(args.positions_out, sim->positions_csv);
        !s.ok()) {
      return Fail(cmd, s);
    }
  }
  if (Status s = WriteFileAtomically(args.output, sim->csv); !s.ok()) {
    return Fail(cmd, s);
  }
  if (args.output != "-") {
    std::cerr << "macrocal simulate: " << sim->devices << " devices, "
              << sim->rows << " observations -> " << args.output << "\n";
  }
  return 0;
}

}  // namespace

void AddSimulateCommand(CLI::App& app, const CommandLine& line, Action* run) {
  auto args = std::make_shared<SimulateArgs>();
  args->registry = line.registry;
  std::string layouts;
  for (const SimulatorPlugin* s : line.registry->simulators()) {
    layouts += (layouts.empty() ? "" : ", ") + s->layout;
  }
  CLI::App* cmd = app.add_subcommand(
      "simulate", "simulate a test network: " + layouts +
                      " (simulate LAYOUT --help shows its options)");
  cmd->add_option("layout", args->layout, layouts)->required();
  cmd->add_option("-o,--output", args->output, "output CSV ('-' = stdout)")
      ->capture_default_str();
  cmd->add_option("--truth-params", args->truth_params,
                  "also write the true parameters (JSON)");
  cmd->add_option("--positions-out", args->positions_out,
                  "also write the devices' true positions (CSV device,x,y in "
                  "the unit of the truth), for fit --positions");
  const std::string layout = LayoutNamed(line.argc, line.argv, *line.registry);
  if (const SimulatorPlugin* plugin = line.registry->FindSimulator(layout)) {
    args->layout_flags.Add(cmd, plugin->options, "layout " + layout,
                           /*with_option_flag=*/false);
  }
  args->fault_flags.Add(cmd, FaultInjectionOptions(), "fault injection",
                        /*with_option_flag=*/false);
  cmd->callback([args, run] { *run = [args] { return RunSimulate(*args); }; });
}

}  // namespace macrocal::cli
