// macrocal simulate {calamari|grid|random}: seeded TOF testbeds (cm).
#include <iostream>
#include <memory>

#include "cli_common.h"
#include "clock_commands.h"
#include "commands.h"
#include "macrocal/atomic_file.h"
#include "macrocal/output_paths.h"
#include "ranging/tof_simulator.h"

namespace macrocal::cli {
namespace {

struct SimulateArgs {
  std::string layout;
  std::string output = "-";
  std::string truth_params;
  ranging::SimulationOptions options;
  clock::ClockSimulationOptions clock;
};

int RunSimulate(const SimulateArgs& args) {
  if (Status s = CheckOutputPaths(
          {}, {{"-o", args.output}, {"--truth-params", args.truth_params}});
      !s.ok()) {
    return Fail("simulate", s);
  }
  ranging::SimulationOptions o = args.options;
  if (args.layout == "clock") {
    clock::ClockSimulationOptions c = args.clock;
    c.seed = args.options.seed;
    return RunClockSimulate(c, args.output, args.truth_params);
  }
  if (args.layout == "calamari") {
    o.layout = ranging::Layout::kCalamari;
  } else if (args.layout == "grid") {
    o.layout = ranging::Layout::kGrid;
  } else if (args.layout == "random") {
    o.layout = ranging::Layout::kRandom;
  } else {
    return Fail("simulate",
                InvalidArgument("unknown layout '" + args.layout +
                                "' (calamari, grid, random, clock)"));
  }
  Result<ranging::Simulation> sim = ranging::SimulateTof(o);
  if (!sim.ok()) return Fail("simulate", sim.status());
  if (!args.truth_params.empty()) {
    Status s = WriteFileAtomically(
        args.truth_params,
        ranging::TrueParametersJson(*sim).dump(
            2, ' ', false, nlohmann::json::error_handler_t::replace) +
            "\n");
    if (!s.ok()) return Fail("simulate", s);
  }
  Status s = WriteFileAtomically(args.output, ranging::SimulationToCsv(*sim));
  if (!s.ok()) return Fail("simulate", s);
  if (args.output != "-") {
    std::cerr << "macrocal simulate: " << sim->devices.size() << " devices, "
              << sim->rows.size() << " observations -> " << args.output << "\n";
  }
  return 0;
}

}  // namespace

void AddSimulateCommand(CLI::App& app, Action* run) {
  auto args = std::make_shared<SimulateArgs>();
  CLI::App* cmd = app.add_subcommand(
      "simulate",
      "simulate a TOF ranging testbed (distances in cm; clock = a "
      "reference-broadcast clock network, ns): calamari = the "
      "paper's 32-node 8x4 grid, grid, random (geometric)");
  cmd->add_option("layout", args->layout, "calamari, grid, random or clock")
      ->required();
  cmd->add_option("--seed", args->options.seed, "random seed")
      ->capture_default_str();
  cmd->add_option("-o,--output", args->output, "output CSV ('-' = stdout)")
      ->capture_default_str();
  cmd->add_option("--truth-params", args->truth_params,
                  "also write the true parameters (parameter-file JSON)");
  cmd->add_option("--nx", args->options.grid_x, "grid columns")
      ->capture_default_str();
  cmd->add_option("--ny", args->options.grid_y, "grid rows")
      ->capture_default_str();
  cmd->add_option("--spacing", args->options.spacing_cm, "grid spacing, cm")
      ->capture_default_str();
  cmd->add_option("--devices", args->options.devices, "devices (random)")
      ->capture_default_str();
  cmd->add_option("--radius", args->options.radius_cm,
                  "neighbour radius, cm (random)")
      ->capture_default_str();
  cmd->add_option("--min-distance", args->options.min_distance_cm,
                  "shortest range, cm (random)")
      ->capture_default_str();
  cmd->add_option("--neighbours", args->options.mean_neighbours,
                  "mean neighbours per device (random)")
      ->capture_default_str();
  cmd->add_option("--repeats", args->options.repeats,
                  "estimates per ordered pair")
      ->capture_default_str();
  cmd->add_option("--outliers", args->options.outlier_fraction,
                  "fraction of estimates turned into gross errors (a late "
                  "echo: --outlier-factor times long); adds a column outlier")
      ->capture_default_str();
  cmd->add_option("--outlier-factor", args->options.outlier_factor,
                  "how many times too long an outlier reads")
      ->capture_default_str();
  cmd->add_flag("--noise-free", args->options.noise_free,
                "no frequency, orientation or detection-lag effects: the data "
                "follow eq. (7) exactly");
  ranging::DeviceVariation& v = args->options.variation;
  cmd->add_option("--startup-mean", v.startup_mean_cm,
                  "mean start-up delay per device and role, cm")
      ->capture_default_str();
  cmd->add_option("--startup-sd", v.startup_sd_cm, "its spread, cm")
      ->capture_default_str();
  cmd->add_option("--gain-min", v.gain_min, "smallest gain share")
      ->capture_default_str();
  cmd->add_option("--gain-max", v.gain_max, "largest gain share (<= 0.5)")
      ->capture_default_str();
  cmd->add_option("--frequency-effect", v.frequency_effect_per_khz,
                  "gain lost per kHz of sounder/detector mismatch")
      ->capture_default_str();
  cmd->add_option("--orientation-effect", v.orientation_effect,
                  "gain lost at the worst bearing")
      ->capture_default_str();
  cmd->add_option("--lag-sd", v.detection_lag_sd_cm,
                  "detection lag spread (half-normal), cm")
      ->capture_default_str();
  cmd->add_option("--lag-relative", v.detection_lag_relative,
                  "extra detection lag spread per cm of distance")
      ->capture_default_str();
  clock::ClockSimulationOptions& c = args->clock;
  cmd->add_option("--clocks", c.clocks, "clocks (clock)")
      ->capture_default_str();
  cmd->add_option("--broadcasters", c.broadcasters,
                  "broadcasters on a line, one domain each (clock)")
      ->capture_default_str();
  cmd->add_option("--events", c.events, "broadcasts per broadcaster (clock)")
      ->capture_default_str();
  cmd->add_option("--range", c.range,
                  "hearing range in broadcaster spacings (clock; > 0.5 "
                  "links neighbouring domains)")
      ->capture_default_str();
  cmd->add_option("--offset-sd", c.offset_sd_ns, "clock offset spread, ns")
      ->capture_default_str();
  cmd->add_option("--skew-sd", c.skew_sd_ppm, "clock skew spread, ppm")
      ->capture_default_str();
  cmd->add_option("--jitter", c.jitter_ns, "reception jitter (sd), ns")
      ->capture_default_str();
  cmd->add_option("--duration", c.duration_s, "span of the broadcasts, s")
      ->capture_default_str();
  cmd->add_option("--start", c.start_ns, "true time of the first span, ns")
      ->capture_default_str();
  cmd->callback([args, run] { *run = [args] { return RunSimulate(*args); }; });
}

}  // namespace macrocal::cli
