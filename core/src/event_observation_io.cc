#include "macrocal/event_observation_io.h"

#include <algorithm>
#include <string>
#include <string_view>
#include <unordered_map>

namespace macrocal {
namespace {

// The smallest and largest integer part of the readings and truths read so
// far and the lines they are on: every new one must keep max − min within
// int64.
class Span {
 public:
  // Fails naming `where` when `v` is too far from an earlier number.
  Status Add(const ExactNumber& v, const std::string& where,
             std::string_view what, std::string_view text, int64_t line) {
    if (line_lo_ < 0) {
      lo_ = hi_ = v.whole;
      line_lo_ = line_hi_ = line;
      return Status::Ok();
    }
    const int64_t lo = std::min(lo_, v.whole), hi = std::max(hi_, v.whole);
    int64_t span = 0;
    if (__builtin_sub_overflow(hi, lo, &span)) {
      const int64_t other = v.whole < lo_ ? line_hi_ : line_lo_;
      return InvalidInput(
          where + ": " + std::string(what) + " " + QuotedForMessage(text) +
          " is more than 9223372036854775807 units (2^63 - 1) away from the "
          "reading or truth on line " +
          std::to_string(other) +
          ": their difference could not be formed exactly as a 64-bit "
          "integer");
    }
    if (v.whole < lo_) {
      lo_ = v.whole;
      line_lo_ = line;
    }
    if (v.whole > hi_) {
      hi_ = v.whole;
      line_hi_ = line;
    }
    return Status::Ok();
  }

 private:
  int64_t lo_ = 0, hi_ = 0;
  int64_t line_lo_ = -1, line_hi_ = -1;
};

Status MissingColumn(const CsvTable& table, const std::string& column,
                     const EventColumns& columns, const std::string& why) {
  std::string have;
  for (const auto& h : table.header()) have += (have.empty() ? "" : ", ") + h;
  return InvalidInput(table.name() + ":1: missing column '" + column + "'" +
                      why + " (these observations need " + columns.event +
                      ", " + columns.device + ", " + columns.value +
                      "; the header has: " + have + ")");
}

}  // namespace

Result<EventObservations> ReadEventObservations(
    const CsvTable& table, const EventColumns& columns,
    const EventReadOptions& options) {
  const int c_event = table.ColumnIndex(columns.event);
  const int c_device = table.ColumnIndex(columns.device);
  const int c_value = table.ColumnIndex(columns.value);
  for (const auto& [c, name] : {std::pair{c_event, &columns.event},
                                {c_device, &columns.device},
                                {c_value, &columns.value}}) {
    if (c < 0) return MissingColumn(table, *name, columns, "");
  }
  const auto optional = [&](const std::string& name) {
    return name.empty() ? -1 : table.ColumnIndex(name);
  };
  const int c_truth = optional(columns.truth);
  const int c_weight = optional(columns.weight);
  const int c_correction = optional(columns.correction);
  const int c_order = optional(columns.order);
  if (c_truth < 0 && options.require_truth) {
    return MissingColumn(table, columns.truth, columns,
                         ", which this command needs (the known answer)");
  }
  if (table.num_rows() == 0 && !options.allow_empty) {
    return InvalidInput(table.name() +
                        ": no observations (the file has a header only)");
  }
  EventObservations obs;
  std::vector<double>& corrections = obs.correction;
  const int64_t n = table.num_rows();
  obs.event.reserve(n);
  obs.device.reserve(n);
  obs.value.reserve(n);
  obs.input_row.reserve(n);
  std::unordered_map<std::string, int32_t> event_index;
  std::unordered_map<int64_t, int64_t> seen;  // event·2^32 + device → row
  Span span;
  for (int64_t row = 0; row < n; ++row) {
    const std::string_view ev = table.Field(row, c_event);
    const std::string_view id = table.Field(row, c_device);
    auto [it, fresh] = event_index.emplace(
        std::string(ev), static_cast<int32_t>(obs.event_ids.size()));
    if (fresh) {
      if (const char* why = InvalidDeviceId(ev)) {
        return InvalidInput(table.Where(row, c_event) + ": event id " +
                            QuotedForMessage(ev) + " " + why);
      }
      obs.event_ids.emplace_back(ev);
    }
    const int32_t e = it->second;
    const int32_t known = obs.devices.size();
    const int32_t d = obs.devices.Intern(id);
    if (d >= known) {
      if (const char* why = InvalidDeviceId(id)) {
        return InvalidInput(table.Where(row, c_device) + ": " +
                            columns.device_kind + " id " +
                            QuotedForMessage(id) + " " + why);
      }
    }
    const int64_t key = (static_cast<int64_t>(e) << 32) | d;
    if (auto [s, ok] = seen.emplace(key, row); !ok) {
      return InvalidInput(table.Where(row, c_device) + ": " +
                          columns.device_kind + " " + QuotedForMessage(id) +
                          " is listed twice for event " + QuotedForMessage(ev) +
                          " (first on line " +
                          std::to_string(table.LineNumber(s->second)) + ")");
    }
    const int64_t line = table.LineNumber(row);
    const std::string_view text = table.Field(row, c_value);
    Result<ExactNumber> raw =
        ParseExactNumber(text, table.Where(row, c_value), columns.value);
    if (!raw.ok()) return raw.status();
    ExactNumber value = *raw;
    if (c_correction >= 0) {
      const std::string_view correction_text = table.Field(row, c_correction);
      Result<ExactNumber> correction = ParseExactNumber(
          correction_text, table.Where(row, c_correction), columns.correction);
      if (!correction.ok()) return correction.status();
      corrections.push_back(correction->ToDouble());
      if (!Subtract(*raw, *correction, &value)) {
        return InvalidInput(table.Where(row, c_correction) + ": " +
                            columns.value + " " + QuotedForMessage(text) +
                            " minus " + columns.correction + " " +
                            QuotedForMessage(correction_text) +
                            " is out of range: its integer part does not fit "
                            "a 64-bit integer");
      }
    }
    if (Status s = span.Add(value, table.Where(row, c_value),
                            c_correction >= 0 ? columns.value + " (minus its " +
                                                    columns.correction + ")"
                                              : columns.value,
                            text, line);
        !s.ok()) {
      return s;
    }
    if (c_truth >= 0) {
      const std::string_view truth_text = table.Field(row, c_truth);
      Result<ExactNumber> truth = ParseExactNumber(
          truth_text, table.Where(row, c_truth), columns.truth);
      if (!truth.ok()) return truth.status();
      if (Status s = span.Add(*truth, table.Where(row, c_truth), columns.truth,
                              truth_text, line);
          !s.ok()) {
        return s;
      }
      obs.truth.push_back(*truth);
    }
    if (c_weight >= 0) {
      Result<double> w =
          ParseFiniteDouble(table.Field(row, c_weight),
                            table.Where(row, c_weight), columns.weight);
      if (!w.ok()) return w.status();
      if (!(*w > 0)) {
        return InvalidInput(table.Where(row, c_weight) + ": " + columns.weight +
                            " must be > 0, found " +
                            QuotedForMessage(table.Field(row, c_weight)));
      }
      obs.weight.push_back(*w);
    }
    if (c_order >= 0) {
      Result<double> o = ParseFiniteDouble(
          table.Field(row, c_order), table.Where(row, c_order), columns.order);
      if (!o.ok()) return o.status();
      obs.order.push_back(*o);
    }
    obs.event.push_back(e);
    obs.device.push_back(d);
    obs.value.push_back(value);
    obs.input_row.push_back(row);
  }
  if (n > 0 && options.require_shared_event) {
    std::vector<int32_t> readings(obs.event_ids.size(), 0);
    for (int32_t e : obs.event) ++readings[e];
    if (std::none_of(readings.begin(), readings.end(),
                     [](int32_t k) { return k >= 2; })) {
      return InvalidInput(table.name() + ": no event is seen by two " +
                          columns.device_kind +
                          "s; devices can only be compared through events "
                          "they share");
    }
  }
  return obs;
}

}  // namespace macrocal
