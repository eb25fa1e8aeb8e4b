#include "clock/receptions.h"

#include <algorithm>
#include <string>
#include <string_view>
#include <unordered_map>

namespace macrocal::clock {

namespace {

// The smallest and largest integer part of the times and truths read so far
// and the lines they are on: every new one must keep max − min within int64.
class TimeSpan {
 public:
  // Fails naming `where` when `t` is too far from an earlier time.
  Status Add(const ExactNumber& t, const std::string& where,
             std::string_view what, std::string_view text, int64_t line) {
    if (line_lo_ < 0) {
      lo_ = hi_ = t.whole;
      line_lo_ = line_hi_ = line;
      return Status::Ok();
    }
    const int64_t lo = std::min(lo_, t.whole), hi = std::max(hi_, t.whole);
    int64_t span = 0;
    if (__builtin_sub_overflow(hi, lo, &span)) {
      const int64_t other = t.whole < lo_ ? line_hi_ : line_lo_;
      return InvalidInput(
          where + ": " + std::string(what) + " " + QuotedForMessage(text) +
          " is more than 9223372036854775807 units (2^63 - 1) away from the "
          "time or truth on line " +
          std::to_string(other) +
          ": differences of times could not be formed exactly as 64-bit "
          "integers");
    }
    if (t.whole < lo_) {
      lo_ = t.whole;
      line_lo_ = line;
    }
    if (t.whole > hi_) {
      hi_ = t.whole;
      line_hi_ = line;
    }
    return Status::Ok();
  }

 private:
  int64_t lo_ = 0, hi_ = 0;
  int64_t line_lo_ = -1, line_hi_ = -1;
};

}  // namespace

std::vector<std::vector<int64_t>> Receptions::ByEvent() const {
  std::vector<std::vector<int64_t>> by(event_names.size());
  for (int64_t i = 0; i < size(); ++i) by[event[i]].push_back(i);
  return by;
}

Result<Receptions> ReadReceptions(const CsvTable& table,
                                  const ReceptionColumns& columns) {
  const auto need = [&](const std::string& name) -> Result<int> {
    const int c = table.ColumnIndex(name);
    if (c < 0) {
      return Status(StatusCode::kNotFound,
                    table.name() + ":1: missing column '" + name +
                        "' (clock receptions need event, receiver, time)");
    }
    return c;
  };
  Result<int> ce = need(columns.event);
  if (!ce.ok()) return ce.status();
  Result<int> cr = need(columns.receiver);
  if (!cr.ok()) return cr.status();
  Result<int> ct = need(columns.time);
  if (!ct.ok()) return ct.status();
  const int c_truth = table.ColumnIndex(columns.truth);
  const int c_delay =
      columns.delay.empty() ? -1 : table.ColumnIndex(columns.delay);
  const int c_weight = table.ColumnIndex(columns.weight);

  Receptions r;
  std::unordered_map<std::string, int32_t> event_index;
  std::unordered_map<int64_t, int64_t> seen;  // event·2^32 + receiver → row
  TimeSpan span;
  for (int64_t row = 0; row < table.num_rows(); ++row) {
    const std::string_view ev = table.Field(row, *ce);
    const std::string_view rx = table.Field(row, *cr);
    if (ev.empty())
      return InvalidInput(table.Where(row, *ce) + ": empty event id");
    if (rx.empty()) {
      return InvalidInput(table.Where(row, *cr) + ": empty receiver id");
    }
    auto [it, fresh] = event_index.emplace(
        std::string(ev), static_cast<int32_t>(r.event_names.size()));
    if (fresh) {
      if (const char* why = InvalidDeviceId(ev)) {
        return InvalidInput(table.Where(row, *ce) + ": event id " +
                            QuotedForMessage(ev) + " " + why);
      }
      r.event_names.emplace_back(ev);
    }
    const int32_t e = it->second;
    const int32_t known = r.receivers.size();
    const int32_t d = r.receivers.Intern(rx);
    if (d >= known) {
      if (const char* why = InvalidDeviceId(rx)) {
        return InvalidInput(table.Where(row, *cr) + ": receiver id " +
                            QuotedForMessage(rx) + " " + why);
      }
    }
    const int64_t key = (static_cast<int64_t>(e) << 32) | d;
    if (auto [s, ok] = seen.emplace(key, row); !ok) {
      return InvalidInput(table.Where(row, *cr) + ": receiver " +
                          QuotedForMessage(rx) + " is listed twice for event " +
                          QuotedForMessage(ev) + " (first on line " +
                          std::to_string(table.LineNumber(s->second)) + ")");
    }
    const std::string_view time_text = table.Field(row, *ct);
    Result<ExactNumber> t =
        ParseExactNumber(time_text, table.Where(row, *ct), "time");
    if (!t.ok()) return t.status();
    ExactNumber time = *t;
    const int64_t line = table.LineNumber(row);
    if (c_delay >= 0) {
      const std::string_view delay_text = table.Field(row, c_delay);
      Result<ExactNumber> delay =
          ParseExactNumber(delay_text, table.Where(row, c_delay), "delay");
      if (!delay.ok()) return delay.status();
      if (!Subtract(*t, *delay, &time)) {
        return InvalidInput(table.Where(row, c_delay) + ": time " +
                            QuotedForMessage(time_text) + " minus delay " +
                            QuotedForMessage(delay_text) +
                            " is out of range: its integer part does not fit "
                            "a 64-bit integer");
      }
    }
    if (Status s = span.Add(time, table.Where(row, *ct),
                            c_delay >= 0 ? "time (minus its delay)" : "time",
                            time_text, line);
        !s.ok()) {
      return s;
    }
    if (c_truth >= 0) {
      const std::string_view truth_text = table.Field(row, c_truth);
      Result<ExactNumber> truth =
          ParseExactNumber(truth_text, table.Where(row, c_truth), "truth");
      if (!truth.ok()) return truth.status();
      if (Status s = span.Add(*truth, table.Where(row, c_truth), "truth",
                              truth_text, line);
          !s.ok()) {
        return s;
      }
      r.truth.push_back(*truth);
    }
    if (c_weight >= 0) {
      Result<double> w = ParseFiniteDouble(
          table.Field(row, c_weight), table.Where(row, c_weight), "weight");
      if (!w.ok()) return w.status();
      if (!(*w > 0)) {
        return InvalidInput(table.Where(row, c_weight) + ": weight '" +
                            std::string(table.Field(row, c_weight)) +
                            "' must be > 0");
      }
      r.weight.push_back(*w);
    }
    r.event.push_back(e);
    r.receiver.push_back(d);
    r.time.push_back(time);
    r.input_row.push_back(row);
  }
  std::vector<int32_t> heard(r.event_names.size(), 0);
  for (int32_t e : r.event) ++heard[e];
  if (std::none_of(heard.begin(), heard.end(),
                   [](int32_t k) { return k >= 2; })) {
    return InvalidInput(table.name() +
                        ": no event is heard by two receivers; clocks can "
                        "only be compared through common events");
  }
  return r;
}

std::vector<int64_t> MedianCentres(const Receptions& receptions) {
  std::vector<std::vector<int64_t>> wholes(receptions.receivers.size());
  for (int64_t i = 0; i < receptions.size(); ++i) {
    wholes[receptions.receiver[i]].push_back(receptions.time[i].whole);
  }
  std::vector<int64_t> centre(wholes.size(), 0);
  for (size_t d = 0; d < wholes.size(); ++d) {
    auto& w = wholes[d];
    if (w.empty()) continue;
    std::nth_element(w.begin(),
                     w.begin() + static_cast<ptrdiff_t>(w.size() / 2), w.end());
    centre[d] = w[w.size() / 2];
  }
  return centre;
}

}  // namespace macrocal::clock
