// ReadEventObservations: with the columns of a built-in event model (or
// generic ones with a correction and an order column), a table is read into
// readings that keep their promises (valid ids, no device twice in an
// event, exact values equal to field − correction, integer parts within
// 2^63 − 1 of each other, positive finite weights, finite order, an event
// seen by two devices when asked for), or refused naming file:line:column.
//
// Input: byte 0 picks the columns and the options; the rest is the CSV.
#include <algorithm>
#include <cmath>
#include <set>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "builtin/builtin_plugins.h"
#include "fuzz/fuzz_support.h"
#include "macrocal/device_registry.h"
#include "macrocal/event_observation_io.h"
#include "macrocal/model_instance.h"

namespace macrocal::fuzz {
namespace {

// The columns of every built-in event model, then generic ones.
const std::vector<EventColumns>& Columns() {
  static const std::vector<EventColumns> columns = [] {
    std::vector<EventColumns> out;
    for (const ModelPlugin* p : BuiltinRegistry().models()) {
      if (p->kind != ObservationKind::kEvents) continue;
      Result<ModelInstance> m =
          CreateModel(BuiltinRegistry(), p->name, nlohmann::json::object());
      if (m.ok()) out.push_back(m->event->columns());
    }
    EventColumns generic;
    generic.correction = "delay";
    generic.order = "t";
    out.push_back(generic);
    out.push_back(EventColumns{});
    return out;
  }();
  return columns;
}

bool Valid(const ExactNumber& v) {
  return v.atto >= 0 && v.atto < ExactNumber::kAttoPerUnit;
}

}  // namespace

void FuzzEventObservations(std::string_view data) {
  if (data.empty()) return;
  const unsigned char pick = static_cast<unsigned char>(data[0]);
  data.remove_prefix(1);
  const EventColumns& columns = Columns()[(pick & 0x0F) % Columns().size()];
  EventReadOptions options;
  options.require_truth = (pick & 0x10) != 0;
  options.allow_empty = (pick & 0x20) != 0;
  options.require_shared_event = (pick & 0x40) == 0;

  const std::string name = "events.csv";
  Result<CsvTable> table = CsvTable::Parse(std::string(data), name);
  if (!table.ok()) return;  // the CSV harness checks these
  Result<EventObservations> read =
      ReadEventObservations(*table, columns, options);
  if (!read.ok()) {
    CheckNamesInput(read.status(), name, data);
    return;
  }
  const EventObservations& obs = *read;
  const CsvTable& t = *table;
  const int64_t n = obs.size();
  const size_t un = static_cast<size_t>(n);
  FUZZ_CHECK(n == t.num_rows(), "rows lost");
  FUZZ_CHECK(n > 0 || options.allow_empty, "an empty table accepted");
  FUZZ_CHECK(obs.device.size() == un && obs.value.size() == un &&
                 obs.input_row.size() == un,
             "columns of different lengths");
  const auto optional = [&](const std::string& column) {
    return column.empty() ? -1 : t.ColumnIndex(column);
  };
  const int c_value = t.ColumnIndex(columns.value);
  const int c_truth = optional(columns.truth);
  const int c_weight = optional(columns.weight);
  const int c_correction = optional(columns.correction);
  const int c_order = optional(columns.order);
  FUZZ_CHECK(c_truth >= 0 || !options.require_truth, "no truth column");
  FUZZ_CHECK(obs.truth.size() == (c_truth >= 0 ? un : 0), "truth length");
  FUZZ_CHECK(obs.weight.size() == (c_weight >= 0 ? un : 0), "weight length");
  FUZZ_CHECK(obs.order.size() == (c_order >= 0 ? un : 0), "order length");
  for (int32_t d = 0; d < obs.devices.size(); ++d) {
    FUZZ_CHECK(InvalidDeviceId(obs.devices.name(d)) == nullptr,
               "invalid device id " + QuotedForMessage(obs.devices.name(d)));
  }
  for (const std::string& e : obs.event_ids) {
    FUZZ_CHECK(InvalidDeviceId(e) == nullptr,
               "invalid event id " + QuotedForMessage(e));
  }
  std::set<std::pair<int32_t, int32_t>> seen;
  std::vector<int> readings(obs.event_ids.size(), 0);
  int64_t lo = 0, hi = 0;
  bool first = true;
  const auto span = [&](const ExactNumber& v) {
    lo = first ? v.whole : std::min(lo, v.whole);
    hi = first ? v.whole : std::max(hi, v.whole);
    first = false;
    int64_t difference;
    FUZZ_CHECK(!__builtin_sub_overflow(hi, lo, &difference),
               "integer parts more than 2^63 - 1 apart");
  };
  for (int64_t i = 0; i < n; ++i) {
    const std::string at = "reading " + std::to_string(i);
    FUZZ_CHECK(obs.event[i] >= 0 && obs.event[i] < obs.num_events() &&
                   obs.device[i] >= 0 && obs.device[i] < obs.devices.size(),
               at + ": index out of range");
    FUZZ_CHECK(seen.emplace(obs.event[i], obs.device[i]).second,
               at + ": a device twice in one event");
    ++readings[obs.event[i]];
    FUZZ_CHECK(obs.input_row[i] == i, at + ": input row");
    FUZZ_CHECK(Valid(obs.value[i]), at + ": fraction out of range");
    Result<ExactNumber> raw = ParseExactNumber(t.Field(i, c_value), "", "");
    FUZZ_CHECK(raw.ok(), at + ": the value field does not parse");
    ExactNumber expected = *raw;
    if (c_correction >= 0) {
      Result<ExactNumber> correction =
          ParseExactNumber(t.Field(i, c_correction), "", "");
      FUZZ_CHECK(correction.ok(), at + ": the correction does not parse");
      FUZZ_CHECK(Subtract(*raw, *correction, &expected),
                 at + ": value - correction out of range");
    }
    FUZZ_CHECK(obs.value[i] == expected,
               at + ": value " + FormatExactNumber(obs.value[i]) +
                   ", expected " + FormatExactNumber(expected));
    span(obs.value[i]);
    if (obs.has_truth()) {
      FUZZ_CHECK(Valid(obs.truth[i]), at + ": truth fraction out of range");
      span(obs.truth[i]);
    }
    if (!obs.weight.empty()) {
      FUZZ_CHECK(std::isfinite(obs.weight[i]) && obs.weight[i] > 0,
                 at + ": weight " + std::to_string(obs.weight[i]));
    }
    if (!obs.order.empty()) {
      FUZZ_CHECK(std::isfinite(obs.order[i]), at + ": order not finite");
    }
  }
  if (n > 0 && options.require_shared_event) {
    FUZZ_CHECK(std::any_of(readings.begin(), readings.end(),
                           [](int k) { return k >= 2; }),
               "no event seen by two devices");
  }
}

}  // namespace macrocal::fuzz

MACROCAL_FUZZ_TARGET(FuzzEventObservations)
