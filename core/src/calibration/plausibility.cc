#include "calibration/plausibility.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "macrocal/number_format.h"

namespace macrocal::calibration_internal {
namespace {

constexpr size_t kWorstShown = 5;

std::string RangeText(const ParameterSpec& spec) {
  const bool low = std::isfinite(spec.plausible_min);
  const bool high = std::isfinite(spec.plausible_max);
  if (low && high) {
    return "in (" + FormatSignificant(spec.plausible_min, 6) + ", " +
           FormatSignificant(spec.plausible_max, 6) + ")";
  }
  if (low) return "> " + FormatSignificant(spec.plausible_min, 6);
  return "< " + FormatSignificant(spec.plausible_max, 6);
}

struct Candidate {
  double severity;  // larger is worse
  int32_t device;
};

}  // namespace

void CheckPlausibleValues(const Model& model, const PairObservations& obs,
                          CalibrationResult* result) {
  const std::vector<ParameterSpec>& specs = model.parameters();
  const ParameterValues& values = result->values;
  const ParameterUncertainty& u = result->uncertainty;
  for (int s = 0; s < static_cast<int>(specs.size()); ++s) {
    const ParameterSpec& spec = specs[s];
    const double lo = spec.plausible_min, hi = spec.plausible_max;
    if (!std::isfinite(lo) && !std::isfinite(hi)) continue;
    std::vector<Candidate> outside, uncertain;
    int64_t estimated = 0;
    for (int32_t d = 0; d < values.num_devices(); ++d) {
      if (values.status(d, s) != ParameterStatus::kEstimated) continue;
      ++estimated;
      const double v = values.value(d, s);
      if (!(v > lo) || !(v < hi)) {
        outside.push_back({std::max(lo - v, v - hi), d});
        continue;
      }
      if (!u.available) continue;
      const double sigma = u.Sigma(d, s);
      if (!std::isfinite(sigma)) continue;
      const double distance = std::min(v - lo, hi - v);
      if (sigma > distance) uncertain.push_back({sigma / distance, d});
    }
    for (int kind = 0; kind < 2; ++kind) {
      std::vector<Candidate>& found = kind == 0 ? outside : uncertain;
      if (found.empty()) continue;
      std::stable_sort(found.begin(), found.end(),
                       [](const Candidate& a, const Candidate& b) {
                         return a.severity > b.severity;
                       });
      ImplausibleValues entry;
      entry.kind = kind == 0 ? "outside" : "uncertain";
      entry.parameter = spec.name;
      entry.range = RangeText(spec);
      entry.count = static_cast<int64_t>(found.size());
      entry.estimated = estimated;
      entry.suggested_mean = spec.default_value;
      std::string worst;
      for (size_t i = 0; i < found.size() && i < kWorstShown; ++i) {
        const int32_t d = found[i].device;
        entry.devices.push_back(obs.devices.name(d));
        entry.worst.push_back(values.value(d, s));
        worst += (i ? ", " : "") + obs.devices.name(d) + " = " +
                 FormatSignificant(values.value(d, s), 4);
        if (kind == 1) worst += " ± " + FormatSignificant(u.Sigma(d, s), 2);
      }
      const std::string what =
          kind == 0 ? " lie outside the range the model declares plausible (" +
                          entry.range + ")"
                    : " have a standard error larger than their distance to "
                      "the bound of the plausible range (" +
                          entry.range +
                          "), so the data do not say that they are plausible";
      result->notes.push_back(
          "implausible values: " + std::to_string(entry.count) + " of " +
          std::to_string(estimated) + " estimated " + spec.name + what +
          "; worst: " + worst +
          ". The observations may not determine them: give a prior, --prior "
          "'*:" +
          spec.name + "=MEAN,SIGMA' (e.g. MEAN " +
          FormatSignificant(spec.default_value, 6) +
          ", the default, and SIGMA the spread expected between devices), or "
          "add observations of these devices (more partners each)");
      result->implausible.push_back(std::move(entry));
    }
  }
}

}  // namespace macrocal::calibration_internal
