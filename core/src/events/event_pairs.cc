#include "events/event_pairs.h"

#include <limits>

namespace macrocal {

EventPairs ReduceToPairs(const EventObservations& obs) {
  EventPairs out;
  out.pairs.devices = obs.devices;
  for (const std::vector<int64_t>& readings : obs.ByEvent()) {
    if (readings.size() < 2) {
      out.single_reading_events += readings.size() == 1;
      continue;
    }
    ++out.events_used;
    out.readings_used += static_cast<int64_t>(readings.size());
    double total = 0;
    for (int64_t i : readings) total += obs.weight_of(i);
    for (size_t a = 0; a < readings.size(); ++a) {
      for (size_t b = a + 1; b < readings.size(); ++b) {
        const int64_t i = readings[a], j = readings[b];
        out.pairs.source.push_back(obs.device[i]);
        out.pairs.target.push_back(obs.device[j]);
        out.pairs.value.push_back(0.0);
        out.pairs.reference.push_back(0.0);
        out.pairs.weight.push_back(obs.weight_of(i) * obs.weight_of(j) / total);
        out.pairs.input_row.push_back(obs.input_row[j]);
        out.first.push_back(i);
        out.second.push_back(j);
        out.event.push_back(obs.event[i]);
      }
    }
  }
  return out;
}

EventPairModel::EventPairModel(const EventModel& model,
                               const EventObservations& readings,
                               const EventPairs& pairs)
    : model_(model), readings_(readings), pairs_(pairs) {}

Status EventPairModel::Linearize(const PairObservations& observations,
                                 const ParameterValues& at,
                                 DesignRows* rows) const {
  if (observations.size() != pairs_.pairs.size()) {
    return Status(StatusCode::kNumerical,
                  "internal: the event pair model was given other pairs");
  }
  ReadingRows reading;
  if (Status s = model_.LinearizeReadings(readings_, at, &reading); !s.ok()) {
    return s;
  }
  const int k = reading.num_slots();
  rows->terms.clear();
  for (int e = 1; e >= 0; --e) {
    for (int s : reading.slots) rows->terms.push_back({e, s});
  }
  const int64_t n = observations.size();
  rows->coefficients.resize(static_cast<size_t>(n) * 2 * k);
  rows->offset.resize(n);
  rows->target.assign(n, 0.0);
  const double c = model_.reading_coefficient();
  for (int64_t p = 0; p < n; ++p) {
    const int64_t i = pairs_.first[p], j = pairs_.second[p];
    double* row = &rows->coefficients[static_cast<size_t>(p) * 2 * k];
    for (int s = 0; s < k; ++s) {
      row[s] = reading.coefficients[static_cast<size_t>(j) * k + s];
      row[k + s] = -reading.coefficients[static_cast<size_t>(i) * k + s];
    }
    rows->offset[p] = reading.offset[j] - reading.offset[i];
    if (c != 0) {
      rows->offset[p] += c * readings_.value[j].Minus(readings_.value[i]);
    }
  }
  return Status::Ok();
}

std::vector<double> EventPairModel::Calibrate(
    const PairObservations& observations, const ParameterValues& values) const {
  DesignRows rows;
  std::vector<double> out(observations.size(),
                          std::numeric_limits<double>::quiet_NaN());
  if (!Linearize(observations, values, &rows).ok()) return out;
  const int width = rows.num_terms();
  for (int64_t p = 0; p < observations.size(); ++p) {
    double v = rows.offset[p];
    bool usable = true;
    for (int t = 0; t < width && usable; ++t) {
      const Term& term = rows.terms[t];
      const int32_t d =
          term.endpoint == 0 ? observations.source[p] : observations.target[p];
      usable = values.usable(d, term.slot);
      v += rows.coefficients[static_cast<size_t>(p) * width + t] *
           values.value(d, term.slot);
    }
    if (usable) out[p] = v;
  }
  return out;
}

std::vector<std::string> EventPairModel::PlausibilityNotes(
    const PairObservations& /*observations*/,
    const ParameterValues& values) const {
  return model_.PlausibilityNotes(readings_, values);
}

}  // namespace macrocal
