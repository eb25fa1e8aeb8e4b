// Synchronising clocks with the library: simulate a multi-hop reference
// broadcast network (24 clocks, 4 broadcasters, times in ns), fit every
// clock's offset and skew jointly with clock c0 as the reference, and check
// the skews against the simulation's truth.
//
//   build/release/examples/library/synchronise_clocks [seed]
//
// Exits 1 when a skew is off by more than 0.01 ppm (the joint fit's error is
// ~1e-3 ppm at the simulator's 50 ns jitter).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>

#include "macrocal/clock/clock_model.h"
#include "macrocal/clock/clock_simulator.h"
#include "macrocal/event_fit.h"

int main(int argc, char** argv) {
  using namespace macrocal;
  clock::ClockSimulationOptions sim_options;
  sim_options.seed = argc > 1 ? std::strtoull(argv[1], nullptr, 10) : 1;
  Result<clock::ClockSimulation> sim = clock::SimulateClocks(sim_options);
  if (!sim.ok()) {
    std::fprintf(stderr, "%s\n", sim.status().message().c_str());
    return 1;
  }
  const EventObservations& receptions = sim->receptions;

  // The model takes every clock's centre (an integer time near its
  // readings, which keeps offsets readable) from the data.
  Result<std::unique_ptr<EventModel>> bare =
      clock::ClockModel::Create(nlohmann::json::object());
  Result<nlohmann::json> options = bare.ok()
                                       ? (*bare)->OptionsFromData(receptions)
                                       : Result<nlohmann::json>(bare.status());
  Result<std::unique_ptr<EventModel>> model =
      options.ok() ? clock::ClockModel::Create(*options)
                   : Result<std::unique_ptr<EventModel>>(options.status());
  if (!model.ok()) {
    std::fprintf(stderr, "%s\n", model.status().message().c_str());
    return 1;
  }

  CalibrationOptions fit_options;  // method joint
  fit_options.gauge = GaugePolicy::kReference;
  fit_options.reference = "c0";  // c0's clock is the global time
  Result<EventFitResult> fit =
      CalibrateEvents(**model, receptions, fit_options);
  if (!fit.ok()) {
    std::fprintf(stderr, "%s\n", fit.status().message().c_str());
    return 1;
  }
  const ParameterValues& values = fit->calibration.values;
  std::printf("%d clocks, %d broadcasts, RMS residual %.1f ns\n",
              receptions.devices.size(), fit->events_used,
              fit->calibration.statistics.rms_residual);

  // The truth relative to c0: clock i runs (1 + s_i)/(1 + s_0) times as
  // fast as c0 (s in ppm).
  const int32_t c0 = receptions.devices.Find("c0");
  double worst = 0;
  std::printf("clock  skew [ppm]  true [ppm]\n");
  for (int32_t d = 0; d < receptions.devices.size(); ++d) {
    const int clock_index = std::atoi(receptions.devices.name(d).c_str() + 1);
    const double true_skew =
        ((1 + 1e-6 * sim->skew_ppm[clock_index]) /
             (1 + 1e-6 * sim->skew_ppm[std::atoi(
                             receptions.devices.name(c0).c_str() + 1)]) -
         1) *
        1e6;
    const double skew = values.value(d, clock::ClockModel::kSkew);
    worst = std::max(worst, std::abs(skew - true_skew));
    std::printf("%-5s  %10.4f  %10.4f\n", receptions.devices.name(d).c_str(),
                skew, true_skew);
  }
  std::printf("largest skew error %.2g ppm\n", worst);
  return worst < 0.01 ? 0 : 1;
}
