// Calibrating a TOF network with the library: simulate the paper's 32-node
// testbed, fit every device jointly, and compare with the truth.
//
//   build/release/examples/library/calibrate_tof_testbed [seed]
//
// Exits 1 when the joint fit's average relative error is above 15 % (9.4 %
// at seed 5; the paper reports 10.1 % on its hardware).
#include <cstdio>
#include <cstdlib>

#include "macrocal/calibration.h"
#include "macrocal/metrics.h"
#include "macrocal/ranging/tof_model.h"
#include "macrocal/ranging/tof_simulator.h"

int main(int argc, char** argv) {
  using namespace macrocal;
  ranging::SimulationOptions sim_options;  // the Calamari 8×4 grid, cm
  sim_options.seed = argc > 1 ? std::strtoull(argv[1], nullptr, 10) : 1;
  Result<ranging::Simulation> sim = ranging::SimulateTof(sim_options);
  if (!sim.ok()) {
    std::fprintf(stderr, "%s\n", sim.status().message().c_str());
    return 1;
  }
  const PairObservations obs = ranging::SimulationToObservations(*sim);

  ranging::TofModel model({.unit = "cm"});
  double joint_error = 1;
  for (Method method : AllMethods()) {
    CalibrationOptions options;
    options.method = method;
    Result<CalibrationResult> fit = Calibrate(model, obs, options);
    if (!fit.ok()) {
      std::fprintf(stderr, "%s: %s\n", ToString(method),
                   fit.status().message().c_str());
      return 1;
    }
    const ErrorSummary e =
        SummarizeErrors(model.Calibrate(obs, fit->values), obs.reference);
    std::printf("%-10s average relative error %5.1f %%, RMSE %6.2f cm\n",
                ToString(method), 100 * e.avg_rel_error, e.rmse);
    if (method == Method::kJoint) joint_error = e.avg_rel_error;
  }

  // The joint fit in detail: the gauge chosen and one device's parameters.
  // (The fitted gains absorb the average frequency-mismatch loss, so they
  // are smaller than the simulator's eq. (7) gains.)
  Result<CalibrationResult> joint = Calibrate(model, obs, {});
  if (!joint.ok()) {
    std::fprintf(stderr, "joint: %s\n", joint.status().message().c_str());
    return 1;
  }
  for (const ComponentGauge& g : joint->gauge) {
    std::printf("\ncomponent %d (%d devices), gauge %s:", g.component,
                g.num_devices, ToString(joint->gauge_policy));
    for (const std::string& d : g.directions) std::printf(" [%s]", d.c_str());
    std::printf("\n");
  }
  for (int slot = 0; slot < model.num_parameters(); ++slot) {
    const ParameterSpec& spec = model.parameters()[slot];
    std::printf("n0 %s = %.4g %s\n", spec.name.c_str(),
                joint->values.value(0, slot), spec.unit.c_str());
  }
  return joint_error < 0.15 ? 0 : 1;
}
