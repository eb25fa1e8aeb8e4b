// Repeated measurements: many rows for the same directed pair and the same
// known answer (e.g. 1000 UWB ranges of one link).
//
// Least squares over all rows treats every repetition as an independent
// observation, so its standard errors shrink as 1/√n. That is honest only
// when the rows' errors are independent; errors that belong to the pair
// (multipath, antenna orientation, a biased truth) do not average away.
// Aggregation makes each pair one observation: its mean (or median) reading,
// weight 1 — times the mean of its rows' weights when the input has weights
// — so the fit's a posteriori σ comes from the scatter between pairs. The
// within-pair spread is kept for the report.
#ifndef MACROCAL_REPEATED_OBSERVATIONS_H_
#define MACROCAL_REPEATED_OBSERVATIONS_H_

#include <cstdint>
#include <string_view>
#include <vector>

#include "macrocal/observations.h"
#include "macrocal/status.h"

namespace macrocal {

enum class Aggregation { kNone, kMean, kMedian };
const char* ToString(Aggregation aggregation);
Result<Aggregation> ParseAggregation(std::string_view name);

struct AggregatedObservations {
  PairObservations observations;  // one row per group; input_row: its first
  std::vector<int64_t> count;     // rows per group
  std::vector<double> within_sd;  // sample SD of the group's values (0: n=1)
};

// Groups rows by (source, target, reference); rows without a reference group
// by (source, target). Groups appear in order of their first row.
AggregatedObservations AggregateRepeatedObservations(
    const PairObservations& observations, Aggregation how);

}  // namespace macrocal

#endif  // MACROCAL_REPEATED_OBSERVATIONS_H_
