#include "clock/receptions.h"

#include <algorithm>
#include <cmath>
#include <unordered_map>

namespace macrocal::clock {

ExactTime ExactTime::Plus(double d) const {
  const double f = fraction + d;
  const double whole_part = std::floor(f);
  ExactTime t;
  t.whole = whole + static_cast<int64_t>(whole_part);
  t.fraction = f - whole_part;
  if (t.fraction >= 1.0) {  // rounding of f − floor(f)
    t.fraction = 0.0;
    ++t.whole;
  }
  return t;
}

Result<ExactTime> ParseExactTime(std::string_view text,
                                 const std::string& where,
                                 std::string_view what) {
  const auto bad = [&](const char* why) -> Status {
    return InvalidInput(where + ": " + std::string(what) + " '" +
                        std::string(text) + "' " + why);
  };
  if (text.empty()) return bad("is empty");
  size_t i = 0;
  bool negative = false;
  if (text[i] == '+' || text[i] == '-') negative = text[i++] == '-';
  const size_t int_begin = i;
  while (i < text.size() && text[i] >= '0' && text[i] <= '9') ++i;
  const size_t int_end = i;
  size_t frac_begin = i, frac_end = i;
  if (i < text.size() && text[i] == '.') {
    frac_begin = ++i;
    while (i < text.size() && text[i] >= '0' && text[i] <= '9') ++i;
    frac_end = i;
  }
  if (int_end == int_begin && frac_end == frac_begin) {
    return bad("is not a number");
  }
  if (i < text.size() && (text[i] == 'e' || text[i] == 'E')) {
    // Scientific notation: through a double (precision of a double).
    Result<double> d = ParseFiniteDouble(text, where, what);
    if (!d.ok()) return d.status();
    if (std::abs(*d) > 9e18) return bad("is out of range");
    ExactTime t;
    t.whole = static_cast<int64_t>(std::floor(*d));
    t.fraction = *d - std::floor(*d);
    return t;
  }
  if (i != text.size()) return bad("is not a number");
  if (int_end - int_begin > 18) return bad("is out of range (over 18 digits)");
  int64_t whole = 0;
  for (size_t k = int_begin; k < int_end; ++k)
    whole = whole * 10 + (text[k] - '0');
  double fraction = 0;
  // Digits from the last: each step is one correctly rounded operation.
  for (size_t k = frac_end; k > frac_begin; --k) {
    fraction = (fraction + (text[k - 1] - '0')) / 10.0;
  }
  ExactTime t{whole, fraction};
  if (t.fraction >= 1.0) t = ExactTime{whole + 1, 0.0};
  if (negative && (t.whole != 0 || t.fraction != 0)) {
    // −(w + f) = −(w + 1) + (1 − f)
    if (t.fraction > 0) {
      t = ExactTime{-t.whole - 1, 1.0 - t.fraction};
    } else {
      t.whole = -t.whole;
    }
  }
  return t;
}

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
    if (fresh) r.event_names.emplace_back(ev);
    const int32_t e = it->second;
    const int32_t d = r.receivers.Intern(std::string(rx));
    const int64_t key = (static_cast<int64_t>(e) << 32) | d;
    if (auto [s, ok] = seen.emplace(key, row); !ok) {
      return InvalidInput(table.Where(row, *cr) + ": receiver '" +
                          std::string(rx) + "' is listed twice for event '" +
                          std::string(ev) + "' (first on line " +
                          std::to_string(table.LineNumber(s->second)) + ")");
    }
    Result<ExactTime> t =
        ParseExactTime(table.Field(row, *ct), table.Where(row, *ct), "time");
    if (!t.ok()) return t.status();
    ExactTime time = *t;
    if (c_delay >= 0) {
      Result<double> delay = ParseFiniteDouble(
          table.Field(row, c_delay), table.Where(row, c_delay), "delay");
      if (!delay.ok()) return delay.status();
      time = time.Plus(-*delay);
    }
    if (c_truth >= 0) {
      Result<ExactTime> truth = ParseExactTime(
          table.Field(row, c_truth), table.Where(row, c_truth), "truth");
      if (!truth.ok()) return truth.status();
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
