#include "macrocal/simulate_request.h"

#include "macrocal/fault_injection.h"
#include "macrocal/version.h"

namespace macrocal {

Result<Simulated> Simulate(const Registry& registry, const std::string& layout,
                           const nlohmann::json& options,
                           const nlohmann::json& fault_options) {
  Result<const SimulatorPlugin*> plugin = registry.Simulator(layout);
  if (!plugin.ok()) return plugin.status();
  Result<nlohmann::json> checked =
      CheckOptions((*plugin)->options, options, "simulate " + layout);
  if (!checked.ok()) return checked.status();
  // Fault options given without a kind would be silently unused.
  if (fault_options.is_object() && !fault_options.empty() &&
      (!fault_options.contains("fault") || fault_options["fault"] == "none")) {
    std::string given;
    for (const auto& [key, value] : fault_options.items()) {
      if (key == "fault") continue;
      given += (given.empty() ? "" : ", ") + key;
    }
    if (!given.empty()) {
      return InvalidArgument("fault options (" + given +
                             ") without a fault kind: give --fault KIND");
    }
  }
  Result<nlohmann::json> fault_checked = CheckOptions(
      FaultInjectionOptions(),
      fault_options.is_null() ? nlohmann::json::object() : fault_options,
      "fault injection");
  if (!fault_checked.ok()) return fault_checked.status();
  Result<FaultInjection> injection =
      FaultInjectionFromJson(*fault_checked, *checked);
  if (!injection.ok()) return injection.status();
  Result<Simulated> sim = (*plugin)->run(*checked);
  if (!sim.ok()) return sim.status();
  if (Status s = InjectFaults(*injection, &*sim); !s.ok()) return s;
  if (sim->truth.is_object())
    sim->truth["macrocal_version"] = MacrocalVersion();
  std::vector<double>().swap(sim->targets.noise_sd);  // can be large
  return sim;
}

}  // namespace macrocal
