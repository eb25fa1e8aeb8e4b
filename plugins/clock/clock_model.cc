#include "clock/clock_model.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace macrocal::clock {

ClockModel::ClockModel(ClockOptions options) : options_(std::move(options)) {
  specs_ = {
      {"offset", options_.unit, 0.0, 0,
       "global − local time at the clock's centre", false},
      {"skew", "ppm", 0.0, 0,
       "rate error: global advances (1 + skew·1e-6) per local unit", false},
  };
}

Result<std::unique_ptr<Model>> ClockModel::Create(const nlohmann::json& json) {
  ClockOptions options;
  if (!json.is_object()) {
    return InvalidArgument("clock model: options must be a JSON object, got " +
                           std::string(json.type_name()));
  }
  for (const auto& [key, value] : json.items()) {
    if (key == "unit" && value.is_string()) {
      options.unit = value.get<std::string>();
      if (options.unit != "ns" && options.unit != "s") {
        return InvalidArgument("clock model: unit must be ns or s, got '" +
                               options.unit + "'");
      }
    } else if (key == "skew" && value.is_boolean()) {
      options.skew = value.get<bool>();
    } else if (key == "time_column" && value.is_string()) {
      options.time_column = value.get<std::string>();
    } else if (key == "delay_column" && value.is_string()) {
      options.delay_column = value.get<std::string>();
      if (options.delay_column == "none") options.delay_column.clear();
    } else if (key == "centres" && value.is_object()) {
      for (const auto& [id, c] : value.items()) {
        if (!c.is_number_integer() ||
            (c.is_number_unsigned() &&
             c.get<uint64_t>() >
                 static_cast<uint64_t>(std::numeric_limits<int64_t>::max()))) {
          return InvalidArgument(
              "clock model: centre of '" + id +
              "' must be an integer that fits 64 bits (-9223372036854775808 "
              "to 9223372036854775807), got " +
              c.dump());
        }
        options.centres[id] = c.get<int64_t>();
      }
    } else {
      return InvalidArgument(
          "clock model: unknown or mistyped option '" + key +
          "' (options: unit, skew, time_column, delay_column, centres)");
    }
  }
  return std::unique_ptr<Model>(new ClockModel(std::move(options)));
}

PairColumns ClockModel::columns() const {
  // Not a pair file: receptions are read by ReadReceptions and reduced to
  // pairs (clock_pairs.h). These names describe the pair store.
  PairColumns c;
  c.source = "receiver_a";
  c.target = "receiver_b";
  c.value = "tau_b";
  c.reference = "tau_a";
  c.weight = "weight";
  return c;
}

std::vector<GaugeDirection> ClockModel::declared_gauge() const {
  std::vector<GaugeDirection> g = {{"offset + c", {1, 0}, false}};
  if (options_.skew) {
    g.push_back(
        {"global time x lambda (offset and 1 + skew of every clock "
         "scaled)",
         {0, 1},
         true});
  }
  return g;
}

ParameterConstraints ClockModel::constraints() const {
  ParameterConstraints c;
  if (!options_.skew) c.fixed_slots = {kSkew};
  return c;
}

nlohmann::json ClockModel::options() const {
  nlohmann::json centres = nlohmann::json::object();
  for (const auto& [id, c] : options_.centres) centres[id] = c;
  return {{"unit", options_.unit},
          {"skew", options_.skew},
          {"time_column", options_.time_column},
          {"delay_column", options_.delay_column},
          {"centres", centres}};
}

ReceptionColumns ClockModel::reception_columns() const {
  ReceptionColumns c;
  c.time = options_.time_column;
  c.delay = options_.delay_column;
  return c;
}

Result<Receptions> ReadClockReceptions(const nlohmann::json& options,
                                       const CsvTable& table) {
  Result<std::unique_ptr<Model>> model = ClockModel::Create(options);
  if (!model.ok()) return model.status();
  return ReadReceptions(
      table, static_cast<const ClockModel&>(**model).reception_columns());
}

Result<std::vector<int64_t>> ClockModel::CentresFor(
    const DeviceRegistry& devices) const {
  std::vector<int64_t> c(devices.size(), 0);
  for (int32_t d = 0; d < devices.size(); ++d) {
    auto it = options_.centres.find(devices.name(d));
    if (it == options_.centres.end()) {
      return InvalidArgument("clock model: no centre for clock '" +
                             devices.name(d) + "'");
    }
    c[d] = it->second;
  }
  return c;
}

void ClockModel::set_device_order(const DeviceRegistry& devices) {
  Result<std::vector<int64_t>> c = CentresFor(devices);
  centre_by_index_ = c.ok() ? *c : std::vector<int64_t>();
}

Status ClockModel::Linearize(const PairObservations& obs,
                             const ParameterValues& at,
                             DesignRows* rows) const {
  (void)at;  // linear in θ
  if (!obs.has_reference()) {
    return InvalidArgument(
        "clock model: pair observations need both local times (reference)");
  }
  Result<std::vector<int64_t>> centre = CentresFor(obs.devices);
  if (!centre.ok()) return centre.status();
  const int64_t n = obs.size();
  rows->terms = {{1, kOffset}, {0, kOffset}, {1, kSkew}, {0, kSkew}};
  rows->coefficients.resize(static_cast<size_t>(n) * 4);
  rows->offset.resize(n);
  rows->target.assign(n, 0.0);
  for (int64_t i = 0; i < n; ++i) {
    const double tau_b = obs.value[i], tau_a = obs.reference[i];
    double* c = &rows->coefficients[i * 4];
    c[0] = 1;
    c[1] = -1;
    c[2] = kPpm * tau_b;
    c[3] = -kPpm * tau_a;
    rows->offset[i] = static_cast<double>((*centre)[obs.target[i]] -
                                          (*centre)[obs.source[i]]) +
                      (tau_b - tau_a);
  }
  return Status::Ok();
}

std::vector<double> ClockModel::Calibrate(const PairObservations& obs,
                                          const ParameterValues& v) const {
  std::vector<double> out(obs.size(), std::numeric_limits<double>::quiet_NaN());
  Result<std::vector<int64_t>> centre = CentresFor(obs.devices);
  if (!centre.ok()) return out;
  for (int64_t i = 0; i < obs.size(); ++i) {
    const int32_t a = obs.source[i], b = obs.target[i];
    if (!v.usable(a, kOffset) || !v.usable(b, kOffset) || !v.usable(a, kSkew) ||
        !v.usable(b, kSkew)) {
      continue;
    }
    out[i] = static_cast<double>((*centre)[b] - (*centre)[a]) +
             (obs.value[i] - obs.reference[i]) + v.value(b, kOffset) -
             v.value(a, kOffset) +
             kPpm * (v.value(b, kSkew) * obs.value[i] -
                     v.value(a, kSkew) * obs.reference[i]);
  }
  return out;
}

void ClockModel::NormalizeGauge(const std::vector<int32_t>& devices,
                                ParameterValues* values) const {
  // The clocks whose skew is estimated define the time scale. A held skew
  // is a convention (the clock's times cannot separate it from its offset),
  // so those clocks take no part in either mean: the canonical point does
  // not depend on their held values, and the core moves each back to its
  // held skew afterwards without changing a prediction (model.h).
  std::vector<int32_t> use, define;
  for (int32_t d : devices) {
    if (d < static_cast<int32_t>(centre_by_index_.size()) &&
        values->usable(d, kOffset) && values->usable(d, kSkew)) {
      use.push_back(d);
      if (values->status(d, kSkew) != ParameterStatus::kHeld) {
        define.push_back(d);
      }
    }
  }
  if (use.empty()) return;
  const bool any_rate = !define.empty();
  if (!any_rate) define = use;
  // Scale about the epoch C (mean centre, an integer) by β = 1/mean(1+s).
  const int64_t first = centre_by_index_[define[0]];
  double mean_centre = 0, mean_rate = 0;
  for (int32_t d : define) {
    mean_centre += static_cast<double>(centre_by_index_[d] - first);
    mean_rate += 1 + kPpm * values->value(d, kSkew);
  }
  const double count = static_cast<double>(define.size());
  const int64_t epoch = first + std::llround(mean_centre / count);
  const double beta = any_rate ? count / mean_rate : 1.0;
  double mean_correction = 0;
  for (int32_t d : use) {
    const double rel = static_cast<double>(centre_by_index_[d] - epoch);
    const double s = values->value(d, kSkew);
    // (1 + s')·1e-6 form, kept accurate for small skews.
    const double s_new = (beta * (1 + kPpm * s) - 1) / kPpm;
    const double o_new = (beta - 1) * rel + beta * values->value(d, kOffset);
    values->value(d, kSkew) = s_new;
    values->value(d, kOffset) = o_new;
  }
  for (int32_t d : define) {
    const double rel = static_cast<double>(centre_by_index_[d] - epoch);
    mean_correction +=
        values->value(d, kOffset) - kPpm * values->value(d, kSkew) * rel;
  }
  mean_correction /= count;
  for (int32_t d : use) values->value(d, kOffset) -= mean_correction;
}

Result<std::unique_ptr<ClockModel>> BuildClockModel(
    const nlohmann::json& options, const Receptions& receptions) {
  Result<std::unique_ptr<Model>> base = ClockModel::Create(options);
  if (!base.ok()) return base.status();
  ClockOptions o = static_cast<ClockModel&>(**base).clock_options();
  const std::vector<int64_t> median = MedianCentres(receptions);
  for (int32_t d = 0; d < receptions.receivers.size(); ++d) {
    o.centres.emplace(receptions.receivers.name(d), median[d]);
  }
  // A given centre must stay within int64 differences of the times, as the
  // times are of each other (ReadReceptions), so that τ = t − centre and
  // every centre difference are exact.
  int64_t lo = std::numeric_limits<int64_t>::max();
  int64_t hi = std::numeric_limits<int64_t>::min();
  for (const ExactNumber& t : receptions.time) {
    lo = std::min(lo, t.whole);
    hi = std::max(hi, t.whole);
  }
  for (const ExactNumber& t : receptions.truth) {
    lo = std::min(lo, t.whole);
    hi = std::max(hi, t.whole);
  }
  for (int32_t d = 0; d < receptions.receivers.size(); ++d) {
    const int64_t c = o.centres.at(receptions.receivers.name(d));
    int64_t span = 0;
    if (__builtin_sub_overflow(std::max(hi, c), std::min(lo, c), &span)) {
      return InvalidArgument(
          "clock model: the centre " + std::to_string(c) + " of clock '" +
          receptions.receivers.name(d) +
          "' is more than 9223372036854775807 units (2^63 - 1) from the "
          "times read: differences could not be formed exactly");
    }
  }
  auto model = std::make_unique<ClockModel>(std::move(o));
  model->set_device_order(receptions.receivers);
  return model;
}

double CorrectionAt(const ParameterValues& values, int32_t d, int64_t centre,
                    const ExactNumber& t) {
  return values.value(d, ClockModel::kOffset) +
         ClockModel::kPpm * values.value(d, ClockModel::kSkew) *
             t.Minus(centre);
}

}  // namespace macrocal::clock
