// Simulating a test network: what `macrocal simulate LAYOUT` does, as one
// library call: the layout's options checked against its specs (defaults
// filled in), then its simulator run (seeded: the same options give the
// same bytes), then, if asked, faults injected (fault_injection.h).
#ifndef MACROCAL_SIMULATE_REQUEST_H_
#define MACROCAL_SIMULATE_REQUEST_H_

#include <nlohmann/json.hpp>
#include <string>

#include "macrocal/registry.h"

namespace macrocal {

// `fault_options`: checked against FaultInjectionOptions(); empty or null
// injects nothing; options without a `fault` kind are an error.
Result<Simulated> Simulate(const Registry& registry, const std::string& layout,
                           const nlohmann::json& options,
                           const nlohmann::json& fault_options = {});

}  // namespace macrocal

#endif  // MACROCAL_SIMULATE_REQUEST_H_
