#include "temperature/temperature_model.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "macrocal/number_format.h"

namespace macrocal::temperature {

TemperatureModel::TemperatureModel(TemperatureOptions options)
    : options_(std::move(options)) {
  specs_ = {
      {"offset", options_.unit, 0.0, 0,
       "correction at the centre reading: calibrated = centre + offset + "
       "gain*(value - centre)",
       false},
      {"gain", "1", 1.0, 0, "scale of the sensor's readings", false},
  };
  // A warmer sensor reads higher: the gain is positive.
  specs_[kGain].plausible_min = 0.0;
}

Result<std::unique_ptr<EventModel>> TemperatureModel::Create(
    const nlohmann::json& json) {
  TemperatureOptions options;
  if (!json.is_object()) {
    return InvalidArgument(
        "temperature model: options must be a JSON object, got " +
        std::string(json.type_name()));
  }
  for (const auto& [key, value] : json.items()) {
    if (key == "unit" && value.is_string()) {
      options.unit = value.get<std::string>();
    } else if (key == "gain" && value.is_boolean()) {
      options.gain = value.get<bool>();
    } else if (key == "value_column" && value.is_string()) {
      options.value_column = value.get<std::string>();
      if (options.value_column.empty()) {
        return InvalidArgument(
            "temperature model: value_column must name a column");
      }
    } else if (key == "order_column" && value.is_string()) {
      options.order_column = value.get<std::string>();
      if (options.order_column == "none") options.order_column.clear();
    } else if (key == "constant_stimulus" && value.is_null()) {
      options.constant_stimulus.reset();
    } else if (key == "constant_stimulus" && value.is_object()) {
      std::map<std::string, double> flat;
      for (const auto& [id, y] : value.items()) {
        if (!y.is_number() || !std::isfinite(y.get<double>())) {
          return InvalidArgument(
              "temperature model: constant_stimulus of '" + id +
              "' must be a finite number (the sensor's mean reading), got " +
              y.dump());
        }
        flat[id] = y.get<double>();
      }
      options.constant_stimulus = std::move(flat);
    } else if (key == "centre" && value.is_null()) {
      options.centre.reset();
    } else if (key == "centre" && value.is_number()) {
      const double c = value.get<double>();
      if (!std::isfinite(c) || std::abs(c) > 1e15) {
        return InvalidArgument(
            "temperature model: centre must be a finite number within "
            "±1e15, got " +
            value.dump());
      }
      options.centre = c;
    } else {
      return InvalidArgument(
          "temperature model: unknown or mistyped option '" + key +
          "' (options: unit, gain, value_column, order_column, centre, "
          "constant_stimulus)");
    }
  }
  return std::unique_ptr<EventModel>(new TemperatureModel(std::move(options)));
}

EventColumns TemperatureModel::columns() const {
  EventColumns c;
  c.event = "event";
  c.device = "sensor";
  c.value = options_.value_column;
  c.order = options_.order_column;
  c.device_kind = "sensor";
  return c;
}

std::vector<GaugeDirection> TemperatureModel::declared_gauge() const {
  std::vector<GaugeDirection> g = {{"offset + c", {1, 0}, false}};
  if (options_.gain) {
    g.push_back(
        {"temperature scale x lambda (offset and gain of every sensor "
         "scaled)",
         {0, 1},
         true});
  }
  return g;
}

ParameterConstraints TemperatureModel::constraints() const {
  ParameterConstraints c;
  if (!options_.gain) c.fixed_slots = {kGain};
  return c;
}

nlohmann::json TemperatureModel::options() const {
  nlohmann::json centre = nullptr;
  if (options_.centre) centre = *options_.centre;
  nlohmann::json flat = nullptr;
  if (options_.constant_stimulus) {
    flat = nlohmann::json::object();
    for (const auto& [id, y] : *options_.constant_stimulus) flat[id] = y;
  }
  return {{"unit", options_.unit},
          {"gain", options_.gain},
          {"value_column", options_.value_column},
          {"order_column",
           options_.order_column.empty() ? "none" : options_.order_column},
          {"centre", centre},
          {"constant_stimulus", flat}};
}

Result<nlohmann::json> TemperatureModel::OptionsFromData(
    const EventObservations& obs) const {
  TemperatureOptions o = options_;
  if (!o.centre) {
    std::vector<double> v;
    v.reserve(obs.value.size());
    for (const ExactNumber& x : obs.value) v.push_back(x.ToDouble());
    double median = 0;
    if (!v.empty()) {
      std::nth_element(
          v.begin(), v.begin() + static_cast<ptrdiff_t>(v.size() / 2), v.end());
      median = v[v.size() / 2];
    }
    o.centre = std::round(median);
    if (!std::isfinite(*o.centre) || std::abs(*o.centre) > 1e15) {
      return InvalidArgument(
          "temperature model: the median reading is beyond ±1e15: give "
          "--centre");
    }
  }
  if (!o.constant_stimulus) {
    o.constant_stimulus = std::map<std::string, double>();
    if (o.gain) {
      // Per sensor, over its events with another reading: its reading y
      // against the mean m of the others'. The slope's t statistic below 3
      // (or no variation at all): no variation a gain could be fitted to.
      const int32_t num_devices = obs.devices.size();
      std::vector<double> n(num_devices, 0), sy(num_devices, 0),
          sm(num_devices, 0), syy(num_devices, 0), smm(num_devices, 0),
          sym(num_devices, 0), y_sum(num_devices, 0), y_n(num_devices, 0);
      for (int64_t i = 0; i < obs.size(); ++i) {
        y_sum[obs.device[i]] += obs.value[i].ToDouble();
        y_n[obs.device[i]] += 1;
      }
      for (const std::vector<int64_t>& event : obs.ByEvent()) {
        if (event.size() < 2) continue;
        double total = 0;
        for (int64_t i : event) total += obs.value[i].ToDouble();
        for (int64_t i : event) {
          const double y = obs.value[i].ToDouble();
          const double m = (total - y) / static_cast<double>(event.size() - 1);
          const int32_t d = obs.device[i];
          n[d] += 1;
          sy[d] += y;
          sm[d] += m;
          syy[d] += y * y;
          smm[d] += m * m;
          sym[d] += y * m;
        }
      }
      // Per component (sensors linked by shared events): does the
      // stimulus vary at all? One-way F of the sensor-centred readings
      // between events against within events: about 1 for a constant
      // stimulus, 1 + k·var(x)/σ² otherwise.
      std::vector<int32_t> root(num_devices);
      for (int32_t d = 0; d < num_devices; ++d) root[d] = d;
      const auto find = [&](int32_t d) {
        while (root[d] != d) d = root[d] = root[root[d]];
        return d;
      };
      const std::vector<std::vector<int64_t>> events = obs.ByEvent();
      for (const std::vector<int64_t>& event : events) {
        for (size_t k = 1; k < event.size(); ++k) {
          root[find(obs.device[event[k]])] = find(obs.device[event[0]]);
        }
      }
      std::vector<double> between(num_devices, 0), within(num_devices, 0),
          between_dof(num_devices, 0), within_dof(num_devices, 0);
      for (const std::vector<int64_t>& event : events) {
        if (event.size() < 2) continue;
        double sum = 0;
        for (int64_t i : event) {
          sum += obs.value[i].ToDouble() -
                 y_sum[obs.device[i]] / y_n[obs.device[i]];
        }
        const double k = static_cast<double>(event.size());
        const double mean = sum / k;
        const int32_t r = find(obs.device[event[0]]);
        between[r] += k * mean * mean;
        between_dof[r] += 1;
        for (int64_t i : event) {
          const double z = obs.value[i].ToDouble() -
                           y_sum[obs.device[i]] / y_n[obs.device[i]] - mean;
          within[r] += z * z;
        }
        within_dof[r] += k - 1;
      }
      std::vector<int> members(num_devices, 0);
      for (int32_t d = 0; d < num_devices; ++d) ++members[find(d)];
      std::vector<uint8_t> flat_component(num_devices, 0);
      for (int32_t r = 0; r < num_devices; ++r) {
        const double bd = between_dof[r] - 1;
        const double wd = within_dof[r] - (members[r] - 1);
        if (bd < 1 || wd < 1) continue;
        const double f = (between[r] / bd) / (within[r] / wd);
        flat_component[r] = !(f >= 2);
      }
      for (int32_t d = 0; d < num_devices; ++d) {
        if (n[d] < 3) continue;
        if (flat_component[find(d)]) {
          (*o.constant_stimulus)[obs.devices.name(d)] = y_sum[d] / y_n[d];
          continue;
        }
        const double vy = syy[d] - sy[d] * sy[d] / n[d];
        const double vm = smm[d] - sm[d] * sm[d] / n[d];
        const double cym = sym[d] - sy[d] * sm[d] / n[d];
        // Relative to the readings' size: sums of squares that cancel to
        // rounding are no variation.
        const double scale = syy[d] / n[d] + smm[d] / n[d];
        const bool flat_y = !(vy > 1e-20 * n[d] * scale);
        const bool flat_m = !(vm > 1e-20 * n[d] * scale);
        bool flat = flat_y || flat_m;
        if (!flat) {
          const double r2 = std::min(1.0, cym * cym / (vy * vm));
          const double t2 = r2 >= 1.0 ? std::numeric_limits<double>::infinity()
                                      : r2 * (n[d] - 2) / (1 - r2);
          flat = t2 < 9;
        }
        if (flat) {
          (*o.constant_stimulus)[obs.devices.name(d)] = y_sum[d] / y_n[d];
        }
      }
    }
  }
  return TemperatureModel(std::move(o)).options();
}

Status TemperatureModel::LinearizeReadings(const EventObservations& obs,
                                           const ParameterValues& /*linear*/,
                                           ReadingRows* rows) const {
  const double c = centre();
  const ExactNumber exact_centre = ExactNumber::FromDouble(c);
  const int64_t n = obs.size();
  rows->slots = {kOffset, kGain};
  rows->coefficients.resize(static_cast<size_t>(n) * 2);
  rows->offset.assign(n, c);
  // Sensors whose stimulus did not vary: their mean reading, else NaN.
  std::vector<double> flat(obs.devices.size(),
                           std::numeric_limits<double>::quiet_NaN());
  if (options_.gain && options_.constant_stimulus) {
    for (const auto& [id, y] : *options_.constant_stimulus) {
      const int32_t d = obs.devices.Find(id);
      if (d >= 0) flat[d] = y;
    }
  }
  for (int64_t i = 0; i < n; ++i) {
    rows->coefficients[2 * i] = 1.0;
    const double y_bar = flat[obs.device[i]];
    if (std::isnan(y_bar)) {
      rows->coefficients[2 * i + 1] = obs.value[i].Minus(exact_centre);
    } else {
      // centre + offset + gain·(ȳ − centre) + (value − ȳ).
      rows->coefficients[2 * i + 1] = y_bar - c;
      rows->offset[i] = c + (obs.value[i].ToDouble() - y_bar);
    }
  }
  return Status::Ok();
}

void TemperatureModel::NormalizeGauge(const DeviceRegistry& /*registry*/,
                                      const std::vector<int32_t>& devices,
                                      ParameterValues* values) const {
  // The sensors whose gain is estimated define the scale. A held gain is a
  // convention (the sensor saw one temperature only), so those sensors take
  // no part in either mean: the canonical point does not depend on their
  // held values, and the core moves each back to its held gain afterwards
  // without changing a calibrated value (model.h).
  std::vector<int32_t> use, define;
  for (int32_t d : devices) {
    if (values->usable(d, kOffset) && values->usable(d, kGain)) {
      use.push_back(d);
      const ParameterStatus s = values->status(d, kGain);
      if (s != ParameterStatus::kHeld && s != ParameterStatus::kFixed) {
        define.push_back(d);
      }
    }
  }
  if (use.empty()) return;
  const bool any_gain = !define.empty() && options_.gain;
  if (!any_gain) define = use;
  double mean_gain = 0;
  for (int32_t d : define) mean_gain += values->value(d, kGain);
  const double count = static_cast<double>(define.size());
  mean_gain /= count;
  // calibrated − centre ↦ λ (calibrated − centre) + μ.
  const double lambda = any_gain && std::isfinite(mean_gain) && mean_gain != 0
                            ? 1 / mean_gain
                            : 1.0;
  if (lambda != 1.0) {
    for (int32_t d : use) {
      values->value(d, kGain) *= lambda;
      values->value(d, kOffset) *= lambda;
    }
  }
  double mean_offset = 0;
  for (int32_t d : define) mean_offset += values->value(d, kOffset);
  mean_offset /= count;
  for (int32_t d : use) values->value(d, kOffset) -= mean_offset;
}

std::vector<std::string> TemperatureModel::PlausibilityNotes(
    const EventObservations& obs, const ParameterValues& values) const {
  std::vector<std::string> notes;
  const int32_t num_devices = obs.devices.size();
  if (values.num_devices() < num_devices) return notes;
  for (int32_t d = 0; d < num_devices; ++d) {
    if (options_.gain && values.usable(d, kGain) &&
        values.status(d, kGain) == ParameterStatus::kEstimated &&
        !(values.value(d, kGain) > 0)) {
      notes.push_back("gain[" + obs.devices.name(d) +
                      "] = " + FormatSignificant(values.value(d, kGain), 6) +
                      " is not positive: the sensor would read the stimulus "
                      "backwards; check its readings and the value column");
    }
  }
  if (!options_.gain) return notes;
  // The estimated stimulus of every event (weighted mean of its calibrated
  // readings) and the reading noise the fit leaves.
  const double c = centre();
  std::vector<double> calibrated(obs.size(),
                                 std::numeric_limits<double>::quiet_NaN());
  for (int64_t i = 0; i < obs.size(); ++i) {
    const int32_t d = obs.device[i];
    if (!values.usable(d, kOffset) || !values.usable(d, kGain)) continue;
    calibrated[i] =
        c + values.value(d, kOffset) +
        values.value(d, kGain) * obs.value[i].Minus(ExactNumber::FromDouble(c));
  }
  const std::vector<std::vector<int64_t>> events = obs.ByEvent();
  std::vector<double> stimulus(events.size(),
                               std::numeric_limits<double>::quiet_NaN());
  double rss = 0, dof = 0;
  for (size_t e = 0; e < events.size(); ++e) {
    double sw = 0, swx = 0;
    int usable = 0;
    for (int64_t i : events[e]) {
      if (std::isnan(calibrated[i])) continue;
      sw += obs.weight_of(i);
      swx += obs.weight_of(i) * calibrated[i];
      ++usable;
    }
    if (usable < 2) continue;
    stimulus[e] = swx / sw;
    for (int64_t i : events[e]) {
      if (std::isnan(calibrated[i])) continue;
      const double r = calibrated[i] - stimulus[e];
      rss += obs.weight_of(i) * r * r / (sw / usable);
    }
    dof += usable - 1;
  }
  if (!(dof > 0)) return notes;
  const double noise = std::sqrt(rss / dof);
  // Per sensor: the spread of the stimulus over the events it read.
  std::vector<double> n(num_devices, 0), mean(num_devices, 0),
      m2(num_devices, 0);
  for (int64_t i = 0; i < obs.size(); ++i) {
    const double x = stimulus[obs.event[i]];
    if (std::isnan(x) || std::isnan(calibrated[i])) continue;
    const int32_t d = obs.device[i];
    n[d] += 1;
    const double delta = x - mean[d];
    mean[d] += delta / n[d];
    m2[d] += delta * (x - mean[d]);
  }
  // Components (sensors linked through shared events), for the shrinkage
  // of the scale below.
  std::vector<int32_t> root(num_devices);
  for (int32_t d = 0; d < num_devices; ++d) root[d] = d;
  const auto find = [&](int32_t d) {
    while (root[d] != d) d = root[d] = root[root[d]];
    return d;
  };
  for (const std::vector<int64_t>& event : events) {
    for (size_t k = 1; k < event.size(); ++k) {
      root[find(obs.device[event[k]])] = find(obs.device[event[0]]);
    }
  }
  std::vector<int> component_size(num_devices, 0);
  for (int32_t d = 0; d < num_devices; ++d) {
    if (n[d] >= 1) ++component_size[find(d)];
  }
  // Per component: the sensors whose estimated gain the shrinkage moves by
  // more than 1 %, and the largest shrinkage.
  std::vector<std::vector<int32_t>> shrunk(num_devices);
  std::vector<double> worst(num_devices, 0), worst_spread(num_devices, 0);
  for (int32_t d = 0; d < num_devices; ++d) {
    if (n[d] < 1 || !values.usable(d, kGain)) continue;
    const ParameterStatus s = values.status(d, kGain);
    if (s != ParameterStatus::kEstimated && s != ParameterStatus::kHeld) {
      continue;
    }
    const double spread = n[d] > 1 ? std::sqrt(m2[d] / (n[d] - 1)) : 0.0;
    const bool listed = options_.constant_stimulus &&
                        options_.constant_stimulus->count(obs.devices.name(d));
    if (spread > 2 * noise && !listed) {
      if (s != ParameterStatus::kEstimated) continue;
      // Least squares on calibrated values with the scale pinned at one
      // sensor: the other gains lower χ² by shrinking, by about
      // (N/2) σ² / var(stimulus) relative to the pinned one (docs).
      const int32_t root_d = find(d);
      const double shrinkage =
          0.5 * component_size[root_d] * noise * noise / (spread * spread);
      if (shrinkage > 0.01) {
        shrunk[root_d].push_back(d);
        if (shrinkage > worst[root_d]) {
          worst[root_d] = shrinkage;
          worst_spread[root_d] = spread;
        }
      }
      continue;
    }
    notes.push_back("gain[" + obs.devices.name(d) +
                    "] is not identified: the stimulus it saw did not vary "
                    "(spread " +
                    FormatSignificant(spread, 3) + " " + options_.unit +
                    " over " + std::to_string(static_cast<int64_t>(n[d])) +
                    " events against a reading noise of " +
                    FormatSignificant(noise, 3) + " " + options_.unit +
                    (s == ParameterStatus::kHeld
                         ? "): it is held at 1"
                         : "): its value is noise; fit with --no-gain or "
                           "on readings of a varying stimulus"));
  }
  for (int32_t r = 0; r < num_devices; ++r) {
    if (shrunk[r].empty()) continue;
    std::string names;
    for (size_t k = 0; k < shrunk[r].size() && k < 4; ++k) {
      names += (k ? ", " : "") + std::string("gain[") +
               obs.devices.name(shrunk[r][k]) + "]";
    }
    if (shrunk[r].size() > 4) {
      names += " and " + std::to_string(shrunk[r].size() - 4) + " more";
    }
    notes.push_back(
        names + (shrunk[r].size() > 1 ? " are" : " is") +
        " poorly identified: the stimulus varied little (sd " +
        FormatSignificant(worst_spread[r], 3) + " " + options_.unit +
        ") against the reading noise (" + FormatSignificant(noise, 3) + " " +
        options_.unit + "), so the gains of this component of " +
        std::to_string(component_size[r]) +
        " sensors are biased by up to about (N/2)*noise^2/var = " +
        FormatSignificant(100 * worst[r], 2) +
        " % toward the sensor the scale is pinned at, beyond their standard "
        "errors; calibrated values hold within the range seen (or fit with "
        "--no-gain)");
  }
  return notes;
}

ReportSection TemperatureModel::Report(const DeviceRegistry& devices,
                                       const ParameterValues& values) const {
  ReportSection r;
  const double c = centre();
  r.lines.push_back(
      "calibrated = centre + offset + gain*(value - centre), "
      "centre = " +
      FormatShortest(c) + " " + options_.unit +
      "; offset at 0 = offset + (1 - gain)*centre");
  r.column_names.push_back("offset at 0 [" + options_.unit + "]");
  std::vector<std::string> column;
  for (int32_t d = 0; d < devices.size(); ++d) {
    if (d >= values.num_devices() || !values.usable(d, kOffset) ||
        !values.usable(d, kGain)) {
      column.emplace_back();
      continue;
    }
    column.push_back(FormatSignificant(
        values.value(d, kOffset) + (1 - values.value(d, kGain)) * c, 8));
  }
  r.columns.push_back(std::move(column));
  return r;
}

}  // namespace macrocal::temperature
