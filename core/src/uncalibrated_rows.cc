#include "macrocal/uncalibrated_rows.h"

#include <cmath>
#include <set>
#include <utility>

namespace macrocal {

UncalibratedRows ExplainUncalibrated(const Model& model,
                                     const PairObservations& observations,
                                     const ParameterValues& values,
                                     const std::vector<bool>& known,
                                     const std::vector<double>& calibrated) {
  UncalibratedRows out;
  const std::vector<ParameterSpec>& specs = model.parameters();
  std::set<std::pair<int32_t, int>> named;
  for (int64_t i = 0; i < observations.size(); ++i) {
    if (std::isfinite(calibrated[i])) continue;
    const int32_t ends[2] = {observations.source[i], observations.target[i]};
    if (!known[ends[0]] || !known[ends[1]]) {
      out.device_unknown.push_back(i);
      continue;
    }
    bool unidentified = false;
    for (size_t s = 0; s < specs.size(); ++s) {
      const int slot = static_cast<int>(s);
      const int32_t device = ends[specs[s].role == 0 ? 0 : 1];
      if (values.usable(device, slot)) continue;
      unidentified = true;
      if (named.emplace(device, slot).second) {
        out.unidentified_parameters.push_back(
            observations.devices.name(device) + ":" + specs[s].name);
      }
    }
    (unidentified ? out.parameter_unidentified : out.not_finite).push_back(i);
  }
  return out;
}

}  // namespace macrocal
