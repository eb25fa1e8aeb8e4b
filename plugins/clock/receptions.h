// Receptions: when each receiver heard each broadcast event, on its own
// clock, read from a CSV file without losing precision.
//
// Input columns (by name, any order): `event` (id of the broadcast),
// `receiver` (clock id), `time` (local reception time, in the model's unit,
// ns or s), optional `truth` (true global time of the event, same unit, for
// evaluation), `delay` (known propagation delay, subtracted from `time`) and
// `weight` (relative weight, > 0; inverse variance of the reading).
//
// Precision. Timestamps reach 1e13 (ns) with sub-nanosecond digits. A time
// is parsed exactly as an integer part (int64) and a fraction in [0, 1)
// (a double, ≈1e-17 absolute), never through one double, and every clock's
// times are centred on an integer centre (its median integer part): the
// model only ever sees τ = (whole − centre) + fraction.
#ifndef MACROCAL_PLUGINS_CLOCK_RECEPTIONS_H_
#define MACROCAL_PLUGINS_CLOCK_RECEPTIONS_H_

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "macrocal/csv_table.h"
#include "macrocal/device_registry.h"
#include "macrocal/status.h"

namespace macrocal::clock {

// A time as integer part plus fraction in [0, 1): value = whole + fraction.
struct ExactTime {
  int64_t whole = 0;
  double fraction = 0;
  // (this − other) as a double; exact to ≈1e-16 relative of the difference.
  double Minus(const ExactTime& other) const {
    return static_cast<double>(whole - other.whole) +
           (fraction - other.fraction);
  }
  double Minus(int64_t other) const {
    return static_cast<double>(whole - other) + fraction;
  }
  // this + d, renormalised (d small compared with 2^53).
  ExactTime Plus(double d) const;
};

// Parses a decimal number ("-12.5", "8605378893.865", "1e3") exactly into
// whole + fraction. Plain decimal notation (up to 18 integer digits) is
// exact; a number with an exponent goes through a double. Errors name
// `where` and `what`.
Result<ExactTime> ParseExactTime(std::string_view text,
                                 const std::string& where,
                                 std::string_view what);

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
  std::vector<ExactTime> time;   // local time, delay already subtracted
  std::vector<ExactTime> truth;  // empty when there is no truth column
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

// Reads and validates: missing column, empty or malformed field, weight ≤ 0,
// a receiver listed twice for one event, no event heard by two receivers —
// each an error naming file:line:column.
Result<Receptions> ReadReceptions(const CsvTable& table,
                                  const ReceptionColumns& columns = {});

// The median integer part of each receiver's times (its centre).
std::vector<int64_t> MedianCentres(const Receptions& receptions);

}  // namespace macrocal::clock

#endif  // MACROCAL_PLUGINS_CLOCK_RECEPTIONS_H_
