#include "faults/fault_rounds.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "faults/leverage.h"
#include "macrocal/event_fit.h"

namespace macrocal::faults_internal {
namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

}  // namespace

std::vector<double> PredictedPairResiduals(const Model& model,
                                           const PairObservations& obs,
                                           const ParameterValues& values) {
  std::vector<double> out(obs.size(), kNan);
  DesignRows rows;
  if (!model.Linearize(obs, values, &rows).ok() || rows.target.empty()) {
    return out;
  }
  const int k = rows.num_terms();
  for (int64_t i = 0; i < obs.size(); ++i) {
    double p = rows.offset[i];
    bool usable = true;
    for (int t = 0; t < k && usable; ++t) {
      const Term& term = rows.terms[t];
      const int32_t d = term.endpoint == 0 ? obs.source[i] : obs.target[i];
      usable = values.usable(d, term.slot);
      p += rows.coefficients[static_cast<size_t>(i) * k + t] *
           values.value(d, term.slot);
    }
    if (usable) out[i] = p - rows.target[i];
  }
  return out;
}

std::vector<double> PredictedReadingResiduals(const EventModel& model,
                                              const EventObservations& obs,
                                              const std::vector<uint8_t>& keep,
                                              const ParameterValues& values) {
  std::vector<double> out(obs.size(), kNan);
  const std::vector<std::optional<ExactNumber>> c =
      CalibrateReadings(model, obs, values);
  for (const std::vector<int64_t>& event : obs.ByEvent()) {
    int64_t anchor = -1;
    double sw = 0, swd = 0;
    for (int64_t i : event) {
      if (!c[i]) continue;
      if (anchor < 0) anchor = i;
      if (!keep[i]) continue;
      sw += obs.weight_of(i);
      swd += obs.weight_of(i) * c[i]->Minus(*c[anchor]);
    }
    if (!(sw > 0)) continue;
    for (int64_t i : event) {
      if (c[i]) out[i] = c[i]->Minus(*c[anchor]) - swd / sw;
    }
  }
  return out;
}

// The fit of one round on the observations not excluded, spread back over
// the dataset's indices.
Result<RoundResiduals> FitRound(const ModelInstance& model, const Dataset& data,
                                const std::vector<uint8_t>& excluded,
                                const CalibrationOptions& options) {
  const int64_t n = data.size();
  std::vector<uint8_t> keep(n);
  std::vector<int64_t> index;  // subset position → dataset index
  for (int64_t i = 0; i < n; ++i) {
    keep[i] = !excluded[i];
    if (keep[i]) index.push_back(i);
  }
  RoundResiduals round;
  round.residual.assign(n, kNan);
  round.weight.assign(n, kNan);
  round.leverage.assign(n, kNan);
  std::vector<double> residual, leverage, weight;
  if (model.kind() == ObservationKind::kPairs) {
    const PairObservations subset = data.pairs.Subset(keep);
    Result<CalibrationResult> fit = Calibrate(*model.pair, subset, options);
    if (!fit.ok()) return fit.status();
    Result<std::vector<double>> h =
        faults_internal::PairLeverages(*model.pair, subset, *fit);
    if (!h.ok()) return h.status();
    residual = fit->residual;
    leverage = std::move(h).value();
    for (int64_t i = 0; i < subset.size(); ++i) {
      weight.push_back(subset.weight_of(i));
    }
    round.dof = fit->statistics.degrees_of_freedom;
    round.predicted =
        PredictedPairResiduals(*model.pair, data.pairs, fit->values);
  } else {
    const EventObservations subset = data.events.Subset(keep);
    Result<EventFitResult> fit = CalibrateEvents(*model.event, subset, options);
    if (!fit.ok()) return fit.status();
    Result<std::vector<double>> h = faults_internal::EventLeverages(
        *model.event, subset, fit->calibration, fit->residual);
    if (!h.ok()) return h.status();
    residual = fit->residual;
    leverage = std::move(h).value();
    for (int64_t i = 0; i < subset.size(); ++i) {
      weight.push_back(subset.weight_of(i));
    }
    round.dof = fit->calibration.statistics.degrees_of_freedom;
    round.predicted = PredictedReadingResiduals(*model.event, data.events, keep,
                                                fit->calibration.values);
  }
  for (size_t k = 0; k < index.size(); ++k) {
    round.residual[index[k]] = residual[k];
    round.leverage[index[k]] = leverage[k];
    round.weight[index[k]] = weight[k];
  }
  return round;
}

// Every device in every role it plays.
std::vector<DeviceRole> DeviceRoles(const Dataset& data) {
  std::map<std::pair<int32_t, int>, std::vector<int64_t>> roles;
  for (int64_t i = 0; i < data.size(); ++i) {
    if (data.kind == ObservationKind::kPairs) {
      roles[{data.pairs.source[i], 0}].push_back(i);
      roles[{data.pairs.target[i], 1}].push_back(i);
    } else {
      roles[{data.events.device[i], 0}].push_back(i);
    }
  }
  std::vector<DeviceRole> out;
  for (auto& [key, readings] : roles) {
    out.push_back({key.first, key.second, std::move(readings)});
  }
  return out;
}

std::vector<double> RawValues(const Dataset& data) {
  std::vector<double> raw(data.size());
  for (int64_t i = 0; i < data.size(); ++i) {
    raw[i] = data.kind == ObservationKind::kPairs
                 ? data.pairs.value[i]
                 : data.events.value[i].ToDouble();
  }
  return raw;
}

// Event models: a device whose readings never change while the events it
// saw are read differently by others.
std::vector<uint8_t> StuckDevices(const Dataset& data) {
  std::vector<uint8_t> stuck(data.devices().size(), 0);
  if (data.kind != ObservationKind::kEvents) return stuck;
  const EventObservations& obs = data.events;
  std::vector<double> lo(obs.devices.size(), INFINITY);
  std::vector<double> hi(obs.devices.size(), -INFINITY);
  std::vector<int64_t> count(obs.devices.size(), 0);
  for (int64_t i = 0; i < obs.size(); ++i) {
    const double v = obs.value[i].ToDouble();
    lo[obs.device[i]] = std::min(lo[obs.device[i]], v);
    hi[obs.device[i]] = std::max(hi[obs.device[i]], v);
    ++count[obs.device[i]];
  }
  for (int32_t d = 0; d < obs.devices.size(); ++d) {
    if (count[d] < 3 || hi[d] > lo[d]) continue;
    // Do the others vary over its events?
    std::set<int32_t> events;
    for (int64_t i = 0; i < obs.size(); ++i) {
      if (obs.device[i] == d) events.insert(obs.event[i]);
    }
    std::map<int32_t, std::pair<double, double>> range;
    for (int64_t i = 0; i < obs.size(); ++i) {
      if (obs.device[i] == d || !events.count(obs.event[i])) continue;
      (void)range;
      const double v = obs.value[i].ToDouble();
      auto [it, inserted] = range.emplace(obs.device[i], std::make_pair(v, v));
      it->second.first = std::min(it->second.first, v);
      it->second.second = std::max(it->second.second, v);
    }
    for (const auto& [other, r] : range) {
      if (r.second > r.first) stuck[d] = 1;
    }
  }
  return stuck;
}

std::string RoleName(const ModelInstance& model, int role) {
  const std::vector<std::string> roles = model.roles();
  return role < static_cast<int>(roles.size()) ? roles[role] : "device";
}

ReadingTest MakeReadingTest(const Dataset& data, int64_t i,
                            const RoundResiduals& round,
                            const RoundTests& tests) {
  ReadingTest r;
  r.observation = i;
  r.line = data.table.LineNumber(data.input_row(i));
  if (data.kind == ObservationKind::kPairs) {
    r.devices = {data.pairs.devices.name(data.pairs.source[i]),
                 data.pairs.devices.name(data.pairs.target[i])};
  } else {
    r.devices = {data.events.devices.name(data.events.device[i])};
  }
  r.residual = round.residual[i];
  r.standardised_residual = tests.w[i];
  r.redundancy = tests.redundancy[i];
  r.testable = tests.testable[i] != 0;
  r.p_value =
      r.testable ? faults_internal::NormalTwoSidedTail(tests.w[i]) : kNan;
  return r;
}

}  // namespace macrocal::faults_internal
