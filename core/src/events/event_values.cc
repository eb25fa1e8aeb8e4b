#include "events/event_values.h"

#include <limits>

namespace macrocal {
namespace {

// c·(value_i − base_i) + offset_i + Σ a·θ, NaN where not usable.
Result<std::vector<double>> Relative(const EventModel& model,
                                     const EventObservations& obs,
                                     const ParameterValues& values,
                                     const std::vector<ExactNumber>& base) {
  ReadingRows rows;
  if (Status s = model.LinearizeReadings(obs, values, &rows); !s.ok()) return s;
  const double c = model.reading_coefficient();
  const int k = rows.num_slots();
  std::vector<double> out(obs.size(), std::numeric_limits<double>::quiet_NaN());
  for (int64_t i = 0; i < obs.size(); ++i) {
    double v = rows.offset[i];
    bool usable = true;
    for (int s = 0; s < k && usable; ++s) {
      const int slot = rows.slots[s];
      usable = values.usable(obs.device[i], slot);
      v += rows.coefficients[static_cast<size_t>(i) * k + s] *
           values.value(obs.device[i], slot);
    }
    if (!usable) continue;
    if (c != 0) v += c * obs.value[i].Minus(base[i]);
    out[i] = v;
  }
  return out;
}

}  // namespace

Result<std::vector<double>> CalibratedWithinEvents(
    const EventModel& model, const EventObservations& obs,
    const ParameterValues& values) {
  std::vector<int64_t> first(obs.num_events(), -1);
  std::vector<ExactNumber> base(obs.size());
  for (int64_t i = 0; i < obs.size(); ++i) {
    if (first[obs.event[i]] < 0) first[obs.event[i]] = i;
    base[i] = obs.value[first[obs.event[i]]];
  }
  return Relative(model, obs, values, base);
}

Result<std::vector<double>> CalibratedMinusTruth(
    const EventModel& model, const EventObservations& obs,
    const ParameterValues& values) {
  if (!obs.has_truth()) {
    return InvalidArgument("the observations have no truth");
  }
  const double c = model.reading_coefficient();
  Result<std::vector<double>> relative =
      Relative(model, obs, values, obs.truth);
  if (!relative.ok() || c == 1) return relative;
  // c ≠ 1: c·(v − t) was formed; the truth itself is (1 − c)·t short.
  for (int64_t i = 0; i < obs.size(); ++i) {
    (*relative)[i] -= (1 - c) * obs.truth[i].ToDouble();
  }
  return relative;
}

}  // namespace macrocal
