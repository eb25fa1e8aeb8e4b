// Test helper: a simulated network with injected faults (simulate_request.h,
// fault_injection.h), run through DetectFaults with the builtin plugins.
#ifndef MACROCAL_TESTS_TESTING_SIMULATED_FAULTS_H_
#define MACROCAL_TESTS_TESTING_SIMULATED_FAULTS_H_

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "builtin/builtin_plugins.h"
#include "macrocal/faults.h"
#include "macrocal/simulate_request.h"

namespace macrocal::testing {

struct SimulatedFaults {
  Simulated simulated;
  FaultReport report;
};

// Simulates `layout` with `options` and `faults`, writes it to a temporary
// file and detects faults with `model` and `model_options` (the weights
// inverse variances when `weights_are_variances`).
inline Result<SimulatedFaults> SimulateAndDetect(
    const std::string& layout, const nlohmann::json& options,
    const nlohmann::json& faults, const std::string& model,
    const nlohmann::json& model_options, bool weights_are_variances = false,
    FaultOptions fault_options = {}) {
  Result<Simulated> sim = Simulate(BuiltinRegistry(), layout, options, faults);
  if (!sim.ok()) return sim.status();
  const std::string path =
      (std::filesystem::temp_directory_path() /
       ("macrocal_simfaults_" + std::to_string(::getpid()) + ".csv"))
          .string();
  { std::ofstream(path) << sim->csv; }
  FitRequest request;
  request.model = model;
  request.model_options = model_options;
  request.input = path;
  request.calibration.weights_are_inverse_variances = weights_are_variances;
  fault_options.max_rounds = 200;
  Result<FaultReport> report =
      DetectFaults(BuiltinRegistry(), request, fault_options);
  std::filesystem::remove(path);
  if (!report.ok()) return report.status();
  return SimulatedFaults{*std::move(sim), *std::move(report)};
}

// The kind reported for device `id` ("" when it is not flagged).
inline std::string FlaggedKind(const FaultReport& report,
                               const std::string& id) {
  for (const DeviceTest& d : report.flagged_devices) {
    if (d.id == id) return d.kind;
  }
  return "";
}

}  // namespace macrocal::testing

#endif  // MACROCAL_TESTS_TESTING_SIMULATED_FAULTS_H_
