// Receptions: when each receiver heard each broadcast event, on its own
// clock, read from a CSV file without losing precision.
//
// Input columns (by name, any order): `event` (id of the broadcast),
// `receiver` (clock id), `time` (local reception time, in the model's unit,
// ns or s), optional `truth` (true global time of the event, same unit, for
// evaluation), `delay` (known propagation delay, subtracted from `time`) and
// `weight` (relative weight, > 0; inverse variance of the reading).
//
// Precision. `time`, `truth` and `delay` are times (exact_time.h): an
// int64 integer part and a fraction held to 1e-18 of the unit, read from
// the digits in any notation ("1700000000000000000", "1.7e18", "1e-3")
// without a double in between; a number whose integer part does not fit
// int64 is refused with its position. `time − delay` is formed exactly, and
// the integer parts of all times and truths of a file must differ by at
// most 2^63 − 1 (refused otherwise), so that every difference of integer
// parts the model forms is an exact int64. Every clock's times are centred on
// an integer centre (its median integer part): the model only ever sees τ =
// (whole − centre) + fraction, rounded once to a double (relative
// precision 1.1e-16 of τ).
#ifndef MACROCAL_PLUGINS_CLOCK_RECEPTIONS_H_
#define MACROCAL_PLUGINS_CLOCK_RECEPTIONS_H_

#include <cstdint>
#include <string>
#include <vector>

#include "macrocal/exact_number.h"
#include "macrocal/csv_table.h"
#include "macrocal/device_registry.h"
#include "macrocal/status.h"

namespace macrocal::clock {

struct ReceptionColumns {
  std::string event = "event";
  std::string receiver = "receiver";
  std::string time = "time";
  std::string truth = "truth";    // optional
  std::string delay = "delay";    // optional
  std::string weight = "weight";  // optional
};

struct Receptions {
  DeviceRegistry receivers;
  std::vector<std::string> event_names;  // event ids, first-seen order
  // One entry per reception (input row order).
  std::vector<int32_t> event;
  std::vector<int32_t> receiver;
  std::vector<ExactNumber> time;   // local time, delay already subtracted
  std::vector<ExactNumber> truth;  // empty when there is no truth column
  std::vector<double> weight;    // empty when every weight is 1
  std::vector<int64_t> input_row;

  int64_t size() const { return static_cast<int64_t>(event.size()); }
  int32_t num_events() const {
    return static_cast<int32_t>(event_names.size());
  }
  bool has_truth() const { return !truth.empty(); }
  double weight_of(int64_t i) const { return weight.empty() ? 1.0 : weight[i]; }
  // Receptions of every event, in input order.
  std::vector<std::vector<int64_t>> ByEvent() const;
};

// Reads and validates: missing column, empty or malformed field, a time,
// truth or delay out of range (or time − delay, or times more than 2^63 − 1
// units apart), weight ≤ 0, a receiver listed twice for one event, no event
// heard by two receivers — each an error naming file:line:column.
Result<Receptions> ReadReceptions(const CsvTable& table,
                                  const ReceptionColumns& columns = {});

// The median integer part of each receiver's times (its centre).
std::vector<int64_t> MedianCentres(const Receptions& receptions);

}  // namespace macrocal::clock

#endif  // MACROCAL_PLUGINS_CLOCK_RECEPTIONS_H_
