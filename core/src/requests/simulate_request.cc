#include "macrocal/simulate_request.h"

namespace macrocal {

Result<Simulated> Simulate(const Registry& registry, const std::string& layout,
                           const nlohmann::json& options) {
  Result<const SimulatorPlugin*> plugin = registry.Simulator(layout);
  if (!plugin.ok()) return plugin.status();
  Result<nlohmann::json> checked =
      CheckOptions((*plugin)->options, options, "simulate " + layout);
  if (!checked.ok()) return checked.status();
  return (*plugin)->run(*checked);
}

}  // namespace macrocal
