#include "macrocal/event_observation_io.h"

#include <algorithm>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace macrocal {
namespace {

// The smallest and largest integer part of the readings and truths read so
// far and the lines they are on: every new one must keep max − min within
// int64.
class Span {
 public:
  // Fails naming `where` when `v` is too far from an earlier number.
  Status Add(const ExactNumber& v, const CsvReader& reader, int column,
             const std::string& what, std::string_view text, int64_t line) {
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
          reader.Where(column) + ": " + what + " " + QuotedForMessage(text) +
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

// The first line of each (event, device) key: open addressing, linear
// probing, grown at half full.
class FirstLines {
 public:
  // The line already listed for `key`, or -1 after listing `line` for it.
  int64_t Insert(uint64_t key, int64_t line) {
    if (2 * (used_ + 1) > slots_.size()) Grow();
    const size_t mask = slots_.size() - 1;
    for (size_t i = Hash(key) & mask;; i = (i + 1) & mask) {
      Slot& slot = slots_[i];
      if (slot.line < 0) {
        slot = Slot{key, line};
        ++used_;
        return -1;
      }
      if (slot.key == key) return slot.line;
    }
  }

 private:
  struct Slot {
    uint64_t key = 0;
    int64_t line = -1;
  };
  static size_t Hash(uint64_t key) {
    key ^= key >> 33;
    key *= 0xff51afd7ed558ccdULL;
    key ^= key >> 33;
    return static_cast<size_t>(key);
  }
  void Grow() {
    std::vector<Slot> old = std::move(slots_);
    slots_.assign(std::max<size_t>(64, old.size() * 2), Slot{});
    used_ = 0;
    for (const Slot& slot : old) {
      if (slot.line >= 0) Insert(slot.key, slot.line);
    }
  }
  std::vector<Slot> slots_;
  size_t used_ = 0;
};

// An exact number field, with ParseExactNumber's message when it is not one.
Result<ExactNumber> ReadExact(const CsvReader& reader, int column,
                              std::string_view what) {
  static const std::string kNowhere;
  const std::string_view text = reader.Field(column);
  Result<ExactNumber> fast = ParseExactNumber(text, kNowhere, what);
  if (fast.ok()) return fast;
  return ParseExactNumber(text, reader.Where(column), what);
}

Result<double> ReadDouble(const CsvReader& reader, int column,
                          std::string_view what) {
  double value = 0;
  const std::string_view text = reader.Field(column);
  if (TryParseFiniteDouble(text, &value)) return value;
  return ParseFiniteDouble(text, reader.Where(column), what);
}

Status MissingColumn(const CsvReader& table, const std::string& column,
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
    CsvReader& table, const EventColumns& columns,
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
  EventObservations obs;
  std::vector<double>& corrections = obs.correction;
  // Room for the whole file once a few thousand rows tell the bytes per row.
  constexpr int64_t kSampleRows = 4096;
  const auto reserve = [&](int64_t n) {
    obs.event.reserve(n);
    obs.device.reserve(n);
    obs.value.reserve(n);
    obs.input_row.reserve(n);
  };
  reserve(kSampleRows);
  DeviceRegistry event_index;
  FirstLines seen;  // event·2^32 + device → line
  Span span;
  Status read_status;
  while (table.Next(&read_status)) {
    const int64_t row = table.row();
    if (row == kSampleRows) {
      const int64_t estimate = table.EstimatedRows();
      reserve(estimate + estimate / 32);
    }
    const std::string_view ev = table.Field(c_event);
    const std::string_view id = table.Field(c_device);
    const int32_t known_events = event_index.size();
    const int32_t e = event_index.Intern(ev);
    if (e >= known_events) {
      if (const char* why = InvalidDeviceId(ev)) {
        return InvalidInput(table.Where(c_event) + ": event id " +
                            QuotedForMessage(ev) + " " + why);
      }
      obs.event_ids.emplace_back(ev);
    }
    const int32_t known = obs.devices.size();
    const int32_t d = obs.devices.Intern(id);
    if (d >= known) {
      if (const char* why = InvalidDeviceId(id)) {
        return InvalidInput(table.Where(c_device) + ": " + columns.device_kind +
                            " id " + QuotedForMessage(id) + " " + why);
      }
    }
    const int64_t line = table.line();
    const uint64_t key =
        (static_cast<uint64_t>(e) << 32) | static_cast<uint32_t>(d);
    if (const int64_t first = seen.Insert(key, line); first >= 0) {
      return InvalidInput(table.Where(c_device) + ": " + columns.device_kind +
                          " " + QuotedForMessage(id) +
                          " is listed twice for event " + QuotedForMessage(ev) +
                          " (first on line " + std::to_string(first) + ")");
    }
    const std::string_view text = table.Field(c_value);
    Result<ExactNumber> raw = ReadExact(table, c_value, columns.value);
    if (!raw.ok()) return raw.status();
    ExactNumber value = *raw;
    if (c_correction >= 0) {
      const std::string_view correction_text = table.Field(c_correction);
      Result<ExactNumber> correction =
          ReadExact(table, c_correction, columns.correction);
      if (!correction.ok()) return correction.status();
      corrections.push_back(correction->ToDouble());
      if (!Subtract(*raw, *correction, &value)) {
        return InvalidInput(table.Where(c_correction) + ": " + columns.value +
                            " " + QuotedForMessage(text) + " minus " +
                            columns.correction + " " +
                            QuotedForMessage(correction_text) +
                            " is out of range: its integer part does not fit "
                            "a 64-bit integer");
      }
    }
    if (Status s = span.Add(value, table, c_value,
                            c_correction >= 0 ? columns.value + " (minus its " +
                                                    columns.correction + ")"
                                              : columns.value,
                            text, line);
        !s.ok()) {
      return s;
    }
    if (c_truth >= 0) {
      const std::string_view truth_text = table.Field(c_truth);
      Result<ExactNumber> truth = ReadExact(table, c_truth, columns.truth);
      if (!truth.ok()) return truth.status();
      if (Status s =
              span.Add(*truth, table, c_truth, columns.truth, truth_text, line);
          !s.ok()) {
        return s;
      }
      obs.truth.push_back(*truth);
    }
    if (c_weight >= 0) {
      Result<double> w = ReadDouble(table, c_weight, columns.weight);
      if (!w.ok()) return w.status();
      if (!(*w > 0)) {
        return InvalidInput(table.Where(c_weight) + ": " + columns.weight +
                            " must be > 0, found " +
                            QuotedForMessage(table.Field(c_weight)));
      }
      obs.weight.push_back(*w);
    }
    if (c_order >= 0) {
      Result<double> o = ReadDouble(table, c_order, columns.order);
      if (!o.ok()) return o.status();
      obs.order.push_back(*o);
    }
    obs.event.push_back(e);
    obs.device.push_back(d);
    obs.value.push_back(value);
    obs.input_row.push_back(row);
  }
  if (!read_status.ok()) return read_status;
  const int64_t n = obs.size();
  if (n == 0 && !options.allow_empty) {
    return InvalidInput(table.name() +
                        ": no observations (the file has a header only)");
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

Result<EventObservations> ReadEventObservations(
    const CsvTable& table, const EventColumns& columns,
    const EventReadOptions& options) {
  Result<std::unique_ptr<CsvReader>> reader =
      CsvReader::FromText(table.text(), table.name());
  if (!reader.ok()) return reader.status();
  return ReadEventObservations(**reader, columns, options);
}

}  // namespace macrocal
