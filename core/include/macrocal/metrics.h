// Error metrics of calibrated readings against known answers.
//
// The paper's "average error" is the mean relative error mean(|d̂ − d*| / d*);
// RMSE and the largest absolute error are in the unit of the readings.
// Observations without a calibrated value (NaN: a parameter they need is not
// identified) are left out and counted, so coverage is visible.
#ifndef MACROCAL_METRICS_H_
#define MACROCAL_METRICS_H_

#include <cstdint>
#include <vector>

namespace macrocal {

struct ErrorSummary {
  int64_t total = 0;         // observations considered
  int64_t evaluated = 0;     // of which had a calibrated value
  double avg_rel_error = 0;  // NaN where a relative error means nothing
  double rmse = 0;
  double max_abs_error = 0;
  double median_abs_error = 0;
  double mean_abs_error = 0;
  double p95_abs_error = 0;  // 95th percentile of |error| (nearest rank)
  double coverage() const {
    return total > 0
               ? static_cast<double>(evaluated) / static_cast<double>(total)
               : 0.0;
  }
};

ErrorSummary SummarizeErrors(const std::vector<double>& calibrated,
                             const std::vector<double>& truth);

// The same for errors given directly (NaN: not evaluated); the relative
// error is not defined (NaN).
ErrorSummary SummarizeAbsoluteErrors(const std::vector<double>& errors);

}  // namespace macrocal

#endif  // MACROCAL_METRICS_H_
