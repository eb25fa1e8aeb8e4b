// Reading pair observations from a CSV table.
//
// Columns are found by name, in any order (the model says which names: for
// ranging `transmitter`, `receiver`, `measured`, optional `truth` and
// `weight`); other columns are ignored here and carried through by `apply`.
// Every problem is reported with file, line and column: a missing column, an
// empty or non-numeric field, NaN or infinity, a reference ≤ 0 where the model
// needs it positive, a weight ≤ 0, a device paired with itself, a file with
// no observations.
#ifndef MACROCAL_PAIR_OBSERVATION_IO_H_
#define MACROCAL_PAIR_OBSERVATION_IO_H_

#include "macrocal/csv_reader.h"
#include "macrocal/csv_table.h"
#include "macrocal/model.h"
#include "macrocal/observations.h"
#include "macrocal/status.h"

namespace macrocal {

struct PairReadOptions {
  bool require_reference = false;  // fail when the reference column is absent
  bool allow_empty = false;        // accept a table with no rows
  // An empty reference field is read as NaN (not known) instead of being an
  // error: the auto-calibration takes a known distance on some rows only.
  bool allow_missing_reference = false;
};

// Reads the records `reader` has left (all of them, when it was just
// opened).
Result<PairObservations> ReadPairObservations(CsvReader& reader,
                                              const PairColumns& columns,
                                              const PairReadOptions& options);
// The same from a table in memory.
Result<PairObservations> ReadPairObservations(const CsvTable& table,
                                              const PairColumns& columns,
                                              const PairReadOptions& options);

}  // namespace macrocal

#endif  // MACROCAL_PAIR_OBSERVATION_IO_H_
