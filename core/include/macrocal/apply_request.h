// Applying a parameter file to readings: what `macrocal apply` does, as one
// library call, for every model the registry knows. The model is rebuilt
// from the file (its name and options), the readings are read with its
// columns (no truth needed), and every input row gets its calibrated value
// in a new column, all input columns kept: a distance for ranging, the
// global time of a reception for clocks (exact: a 19-digit timestamp keeps
// its digits), a calibrated temperature, ...
//
// Rows without a value are explained, by cause: a device not in the
// parameter file, a parameter it needs unidentified there, or a calibration
// function that gives no finite value for the reading.
#ifndef MACROCAL_APPLY_REQUEST_H_
#define MACROCAL_APPLY_REQUEST_H_

#include <cstdint>
#include <string>
#include <vector>

#include "macrocal/progress.h"
#include "macrocal/registry.h"
#include "macrocal/row_filter.h"
#include "macrocal/status.h"

namespace macrocal {

struct ApplyRequest {
  std::string params;  // parameter file ("-": standard input)
  std::string input;   // readings ("-": standard input)
  // Only the input rows where every condition holds (row_filter.h).
  std::vector<RowCondition> where;
  std::string column = "calibrated";
  ProgressSink* progress = nullptr;  // told of the reading; may be null
};

struct ApplyOutcome {
  std::string csv;  // the input rows with the new column
  int64_t rows = 0;
  int64_t uncalibrated = 0;
  // One per cause of rows without a value: "N of M rows have no calibrated
  // value because ...: lines a, b, ..." (lines as in the input file).
  std::vector<std::string> warnings;
};

Result<ApplyOutcome> Apply(const Registry& registry,
                           const ApplyRequest& request);

}  // namespace macrocal

#endif  // MACROCAL_APPLY_REQUEST_H_
