#include "clock/clock_model.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "macrocal/event_fit.h"
#include "macrocal/number_format.h"

namespace macrocal::clock {

ClockModel::ClockModel(ClockOptions options) : options_(std::move(options)) {
  specs_ = {
      {"offset", options_.unit, 0.0, 0,
       "global − local time at the clock's centre", false},
      {"skew", "ppm", 0.0, 0,
       "rate error: global advances (1 + skew·1e-6) per local unit", false},
  };
  // Skew has either sign; a clock cannot run backwards (1 + skew·1e-6 > 0).
  specs_[kSkew].plausible_min = -1e6;
}

Result<std::unique_ptr<EventModel>> ClockModel::Create(
    const nlohmann::json& json) {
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
  return std::unique_ptr<EventModel>(new ClockModel(std::move(options)));
}

EventColumns ClockModel::columns() const {
  EventColumns c;
  c.event = "event";
  c.device = "receiver";
  c.value = options_.time_column;
  c.correction = options_.delay_column;
  c.order = options_.time_column;  // readings in time: steps and drift
  c.device_kind = "receiver";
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
          {"delay_column",
           options_.delay_column.empty() ? "none" : options_.delay_column},
          {"centres", centres}};
}

Result<nlohmann::json> ClockModel::OptionsFromData(
    const EventObservations& obs) const {
  std::vector<std::vector<int64_t>> wholes(obs.devices.size());
  int64_t lo = std::numeric_limits<int64_t>::max();
  int64_t hi = std::numeric_limits<int64_t>::min();
  for (int64_t i = 0; i < obs.size(); ++i) {
    wholes[obs.device[i]].push_back(obs.value[i].whole);
    lo = std::min(lo, obs.value[i].whole);
    hi = std::max(hi, obs.value[i].whole);
  }
  for (const ExactNumber& t : obs.truth) {
    lo = std::min(lo, t.whole);
    hi = std::max(hi, t.whole);
  }
  ClockOptions o = options_;
  for (int32_t d = 0; d < obs.devices.size(); ++d) {
    std::vector<int64_t>& w = wholes[d];
    if (w.empty() || o.centres.count(obs.devices.name(d))) continue;
    std::nth_element(w.begin(),
                     w.begin() + static_cast<ptrdiff_t>(w.size() / 2), w.end());
    o.centres[obs.devices.name(d)] = w[w.size() / 2];
  }
  // A given centre must stay within int64 differences of the times, as the
  // times are of each other, so that τ = t − centre and every difference of
  // centres are exact.
  for (int32_t d = 0; d < obs.devices.size(); ++d) {
    auto it = o.centres.find(obs.devices.name(d));
    if (it == o.centres.end() || lo > hi) continue;
    int64_t span = 0;
    if (__builtin_sub_overflow(std::max(hi, it->second),
                               std::min(lo, it->second), &span)) {
      return InvalidArgument(
          "clock model: the centre " + std::to_string(it->second) +
          " of clock '" + it->first +
          "' is more than 9223372036854775807 units (2^63 - 1) from the "
          "times read: differences could not be formed exactly");
    }
  }
  return ClockModel(std::move(o)).options();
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

Status ClockModel::LinearizeReadings(const EventObservations& obs,
                                     const ParameterValues& /*at: linear*/,
                                     ReadingRows* rows) const {
  Result<std::vector<int64_t>> centre = CentresFor(obs.devices);
  if (!centre.ok()) return centre.status();
  const int64_t n = obs.size();
  rows->slots = {kOffset, kSkew};
  rows->coefficients.resize(static_cast<size_t>(n) * 2);
  rows->offset.assign(n, 0.0);
  for (int64_t i = 0; i < n; ++i) {
    rows->coefficients[2 * i] = 1.0;
    rows->coefficients[2 * i + 1] =
        kPpm * obs.value[i].Minus((*centre)[obs.device[i]]);
  }
  return Status::Ok();
}

void ClockModel::NormalizeGauge(const DeviceRegistry& registry,
                                const std::vector<int32_t>& devices,
                                ParameterValues* values) const {
  Result<std::vector<int64_t>> centres = CentresFor(registry);
  if (!centres.ok()) return;
  const std::vector<int64_t>& centre = *centres;
  // The clocks whose skew is estimated define the time scale. A held skew
  // is a convention (the clock's times cannot separate it from its offset),
  // so those clocks take no part in either mean: the canonical point does
  // not depend on their held values, and the core moves each back to its
  // held skew afterwards without changing a prediction (model.h).
  std::vector<int32_t> use, define;
  for (int32_t d : devices) {
    if (values->usable(d, kOffset) && values->usable(d, kSkew)) {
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
  const int64_t first = centre[define[0]];
  double mean_centre = 0, mean_rate = 0;
  for (int32_t d : define) {
    mean_centre += static_cast<double>(centre[d] - first);
    mean_rate += 1 + kPpm * values->value(d, kSkew);
  }
  const double count = static_cast<double>(define.size());
  const int64_t epoch = first + std::llround(mean_centre / count);
  const double beta = any_rate ? count / mean_rate : 1.0;
  for (int32_t d : use) {
    const double rel = static_cast<double>(centre[d] - epoch);
    const double s = values->value(d, kSkew);
    // (1 + s')·1e-6 form, kept accurate for small skews.
    const double s_new = (beta * (1 + kPpm * s) - 1) / kPpm;
    const double o_new = (beta - 1) * rel + beta * values->value(d, kOffset);
    values->value(d, kSkew) = s_new;
    values->value(d, kOffset) = o_new;
  }
  double mean_correction = 0;
  for (int32_t d : define) {
    const double rel = static_cast<double>(centre[d] - epoch);
    mean_correction +=
        values->value(d, kOffset) - kPpm * values->value(d, kSkew) * rel;
  }
  mean_correction /= count;
  for (int32_t d : use) values->value(d, kOffset) -= mean_correction;
}

std::vector<std::string> ClockModel::PlausibilityNotes(
    const EventObservations& obs, const ParameterValues& values) const {
  if (obs.correction.empty()) return {};
  const std::vector<std::optional<ExactNumber>> t =
      CalibrateReadings(*this, obs, values);
  double srd = 0, sdd = 0, srr = 0;
  int64_t used = 0;
  for (const std::vector<int64_t>& event : obs.ByEvent()) {
    std::vector<int64_t> ok;
    for (int64_t i : event) {
      if (t[i]) ok.push_back(i);
    }
    if (ok.size() < 2) continue;
    double mean_t = 0, mean_d = 0;
    for (int64_t i : ok) {
      mean_t += t[i]->Minus(*t[ok[0]]) / static_cast<double>(ok.size());
      mean_d += obs.correction[i] / static_cast<double>(ok.size());
    }
    for (int64_t i : ok) {
      const double r = t[i]->Minus(*t[ok[0]]) - mean_t;
      const double d = obs.correction[i] - mean_d;
      srd += r * d;
      sdd += d * d;
      srr += r * r;
      ++used;
    }
  }
  if (!(sdd > 0) || !(srr > 0)) return {};
  const double slope = srd / sdd;
  const double r2 = srd * srd / (sdd * srr);
  if (slope > -0.5 || r2 < 0.5) return {};
  return {"the residuals follow the " + options_.delay_column +
          " subtracted from the times (slope " + FormatSignificant(slope, 3) +
          ", R^2 " + FormatSignificant(r2, 3) + " over " +
          std::to_string(used) +
          " readings, against each event's delays about their mean): the "
          "times may already have the delays removed; fit again with the "
          "clock option delay_column set to none"};
}

ReportSection ClockModel::Report(const DeviceRegistry& devices,
                                 const ParameterValues& /*values*/) const {
  ReportSection r;
  r.lines.push_back("global = local + offset + skew*1e-6*(local - centre)");
  r.column_names.push_back("centre [" + options_.unit + "]");
  std::vector<std::string> column;
  for (int32_t d = 0; d < devices.size(); ++d) {
    auto it = options_.centres.find(devices.name(d));
    column.push_back(it == options_.centres.end() ? std::string()
                                                  : std::to_string(it->second));
  }
  r.columns.push_back(std::move(column));
  return r;
}

namespace {

// A time as chronyc prints it: whole ns, us, ms or s, the smallest unit in
// which it has at most four digits; "-" when not finite.
std::string ChronyTime(double seconds, bool sign) {
  if (!std::isfinite(seconds)) return "-";
  const double a = std::abs(seconds);
  const char* unit = "s";
  double scaled = seconds;
  if (a < 9999.5e-9) {
    unit = "ns";
    scaled = seconds * 1e9;
  } else if (a < 9999.5e-6) {
    unit = "us";
    scaled = seconds * 1e6;
  } else if (a < 9999.5e-3) {
    unit = "ms";
    scaled = seconds * 1e3;
  }
  const long long whole = std::llround(scaled);
  std::string text = std::to_string(whole);
  if (sign && whole >= 0) text = "+" + text;
  return text + unit;
}

std::string Padded(const std::string& text, size_t width, bool left) {
  // Widths count code points: "±" is two bytes.
  size_t shown = 0;
  for (unsigned char c : text) shown += (c & 0xC0) != 0x80;
  if (shown >= width) return text;
  const std::string pad(width - shown, ' ');
  return left ? text + pad : pad + text;
}

}  // namespace

std::vector<std::string> ClockModel::SourcesTable(
    const DeviceSummary& summary) const {
  const double to_seconds = options_.unit == "s" ? 1.0 : 1e-9;
  const DeviceRegistry& devices = *summary.devices;
  const ParameterValues& values = *summary.values;
  size_t name_width = 5;
  for (int32_t d = 0; d < devices.size(); ++d) {
    name_width = std::max(name_width, devices.name(d).size());
  }
  std::vector<std::string> lines;
  lines.push_back(
      "sources (as chronyc sources; offset and skew ± one standard error, "
      "Last = residual of the clock's last reading):");
  const std::string header =
      Padded("Clock", name_width, true) + "  " + Padded("Offset", 8, false) +
      "  " + Padded("± σ", 7, false) + "  " + Padded("Skew ppm", 10, false) +
      "  " + Padded("± σ", 8, false) + "  " + Padded("Readings", 8, false) +
      "  " + Padded("Last", 8, false);
  lines.push_back(header);
  lines.push_back(std::string(
      name_width + 2 + 8 + 2 + 7 + 2 + 10 + 2 + 8 + 2 + 8 + 2 + 8, '='));
  auto sigma_of = [&](int32_t d, int slot) {
    const double v = summary.covariance(d, slot, slot);
    return std::isfinite(v) && v >= 0
               ? std::sqrt(v)
               : std::numeric_limits<double>::quiet_NaN();
  };
  for (int32_t d = 0; d < devices.size(); ++d) {
    const bool has_offset = values.usable(d, kOffset);
    const bool has_skew = values.usable(d, kSkew);
    const double offset_sigma = sigma_of(d, kOffset);
    const double skew_sigma = sigma_of(d, kSkew);
    std::string skew = "?", skew_pm = "";
    if (has_skew) {
      skew = FormatFixed(values.value(d, kSkew), 4);
      if (values.value(d, kSkew) >= 0) skew = "+" + skew;
      if (values.status(d, kSkew) != ParameterStatus::kEstimated) {
        skew_pm = ToString(values.status(d, kSkew));
      } else if (std::isfinite(skew_sigma)) {
        skew_pm = "±" + FormatSignificant(skew_sigma, 2);
      }
    }
    std::string offset_pm;
    if (has_offset &&
        values.status(d, kOffset) != ParameterStatus::kEstimated) {
      offset_pm = ToString(values.status(d, kOffset));
    } else if (has_offset && std::isfinite(offset_sigma)) {
      offset_pm = "±" + ChronyTime(offset_sigma * to_seconds, false);
    }
    lines.push_back(
        Padded(devices.name(d), name_width, true) + "  " +
        Padded(has_offset
                   ? ChronyTime(values.value(d, kOffset) * to_seconds, true)
                   : "?",
               8, false) +
        "  " + Padded(offset_pm, 7, false) + "  " + Padded(skew, 10, false) +
        "  " + Padded(skew_pm, 8, false) + "  " +
        Padded(std::to_string(summary.readings[static_cast<size_t>(d)]), 8,
               false) +
        "  " +
        Padded(ChronyTime(
                   summary.last_residual[static_cast<size_t>(d)] * to_seconds,
                   true),
               8, false));
  }
  return lines;
}

}  // namespace macrocal::clock
