// Reading event observations from a CSV table.
//
// Columns are found by name, in any order (the model names them: for clocks
// `event`, `receiver`, `time`; for temperature `event`, `sensor`, `value`),
// with optional `truth` (the event's true value, same unit), `weight`
// (> 0), a correction column whose value is subtracted from the reading
// exactly (a clock's known propagation `delay`) and an order column (a
// number that sorts the events, e.g. the time of day). Other columns are
// ignored here and carried through by `apply`.
//
// Readings, truths and corrections are exact decimals (exact_number.h).
// Their integer parts must all lie within 2^63 − 1 of each other, so that
// every difference of two of them is an exact 64-bit integer. Every problem
// is reported with file:line:column: a missing column, an empty or malformed
// field, an id that is not valid UTF-8 or holds NUL, CR or LF, a weight ≤ 0,
// a device listed twice for one event, a file in which no event has two
// readings (then nothing can be compared).
#ifndef MACROCAL_EVENT_OBSERVATION_IO_H_
#define MACROCAL_EVENT_OBSERVATION_IO_H_

#include <string>

#include "macrocal/csv_reader.h"
#include "macrocal/csv_table.h"
#include "macrocal/event_observations.h"
#include "macrocal/status.h"

namespace macrocal {

struct EventColumns {
  std::string event = "event";
  std::string device = "device";
  std::string value = "value";
  std::string truth = "truth";    // optional; empty: not read
  std::string weight = "weight";  // optional; empty: not read
  std::string correction;         // optional, subtracted; empty: none
  std::string order;              // optional; empty: none
  // What a device is, for messages ("receiver", "sensor").
  std::string device_kind = "device";
};

struct EventReadOptions {
  bool require_truth = false;
  bool allow_empty = false;  // accept a table with no rows
  // Refuse a file in which no event has two readings (nothing to fit);
  // applying parameters needs no shared event.
  bool require_shared_event = true;
};

// Reads the records `reader` has left (all of them, when it was just
// opened).
Result<EventObservations> ReadEventObservations(
    CsvReader& reader, const EventColumns& columns,
    const EventReadOptions& options = {});
// The same from a table in memory.
Result<EventObservations> ReadEventObservations(
    const CsvTable& table, const EventColumns& columns,
    const EventReadOptions& options = {});

}  // namespace macrocal

#endif  // MACROCAL_EVENT_OBSERVATION_IO_H_
