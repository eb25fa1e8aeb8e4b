// Calibrating an array of temperature sensors under a shared stimulus with
// the library: simulate 8 sensors reading the same air for a day (200
// instants, °C), fit every sensor's offset and gain jointly with sensor s0
// as the reference, and compare with the simulation's truth.
//
//   build/release/examples/library/calibrate_temperature_array [seed]
//
// Exits 1 when a gain is off by more than 0.01 or the calibrated sensors
// disagree by more than twice the simulated noise (0.05 °C).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>

#include "macrocal/event_fit.h"
#include "macrocal/temperature/temperature_model.h"
#include "macrocal/temperature/temperature_simulator.h"

int main(int argc, char** argv) {
  using namespace macrocal;
  temperature::TemperatureSimulationOptions sim_options;
  sim_options.seed = argc > 1 ? std::strtoull(argv[1], nullptr, 10) : 1;
  Result<temperature::TemperatureSimulation> sim =
      temperature::SimulateTemperature(sim_options);
  if (!sim.ok()) {
    std::fprintf(stderr, "%s\n", sim.status().message().c_str());
    return 1;
  }
  const EventObservations& readings = sim->readings;

  // The model takes its centre (the median reading) from the data.
  Result<std::unique_ptr<EventModel>> bare =
      temperature::TemperatureModel::Create(nlohmann::json::object());
  Result<nlohmann::json> options = bare.ok()
                                       ? (*bare)->OptionsFromData(readings)
                                       : Result<nlohmann::json>(bare.status());
  Result<std::unique_ptr<EventModel>> model =
      options.ok() ? temperature::TemperatureModel::Create(*options)
                   : Result<std::unique_ptr<EventModel>>(options.status());
  if (!model.ok()) {
    std::fprintf(stderr, "%s\n", model.status().message().c_str());
    return 1;
  }

  CalibrationOptions fit_options;  // method joint
  fit_options.gauge = GaugePolicy::kReference;
  fit_options.reference = "s0";  // the others are calibrated to s0's scale
  Result<EventFitResult> fit = CalibrateEvents(**model, readings, fit_options);
  if (!fit.ok()) {
    std::fprintf(stderr, "%s\n", fit.status().message().c_str());
    return 1;
  }
  const double rms = fit->calibration.statistics.rms_residual;
  std::printf(
      "%d sensors, %d instants: after calibration they agree to "
      "%.3f °C RMS\n",
      readings.devices.size(), fit->events_used, rms);

  // Truth: the stimulus is offset_i + gain_i · reading_i, so on s0's scale
  // sensor i's gain is gain_i / gain_0.
  const int s0 =
      std::atoi(readings.devices.name(readings.devices.Find("s0")).c_str() + 1);
  double worst = 0;
  std::printf("sensor  gain      true\n");
  for (int32_t d = 0; d < readings.devices.size(); ++d) {
    const int i = std::atoi(readings.devices.name(d).c_str() + 1);
    const double gain =
        fit->calibration.values.value(d, temperature::TemperatureModel::kGain);
    const double true_gain = sim->gain[i] / sim->gain[s0];
    worst = std::max(worst, std::abs(gain - true_gain));
    std::printf("%-6s  %.4f  %.4f\n", readings.devices.name(d).c_str(), gain,
                true_gain);
  }
  std::printf("largest gain error %.2g\n", worst);
  return worst < 0.01 && rms < 2 * sim_options.noise ? 0 : 1;
}
