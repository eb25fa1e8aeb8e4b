#include "macrocal/metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace macrocal {
namespace {

// rmse, max, mean, median and 95th percentile of `abs_errors` (reordered).
void Describe(std::vector<double>* abs_errors, ErrorSummary* s) {
  std::vector<double>& e = *abs_errors;
  s->evaluated = static_cast<int64_t>(e.size());
  if (e.empty()) return;
  const double n = static_cast<double>(e.size());
  double sq = 0, sum = 0;
  for (double x : e) {
    sq += x * x;
    sum += x;
    s->max_abs_error = std::max(s->max_abs_error, x);
  }
  s->rmse = std::sqrt(sq / n);
  s->mean_abs_error = sum / n;
  const size_t rank = static_cast<size_t>(std::ceil(0.95 * n)) - 1;
  std::nth_element(e.begin(), e.begin() + static_cast<std::ptrdiff_t>(rank),
                   e.end());
  s->p95_abs_error = e[rank];
  const size_t half = e.size() / 2;
  auto mid = e.begin() + static_cast<std::ptrdiff_t>(half);
  std::nth_element(e.begin(), mid, e.end());
  s->median_abs_error = *mid;
  if (e.size() % 2 == 0) {  // mean of the two middle values
    s->median_abs_error =
        0.5 * (s->median_abs_error + *std::max_element(e.begin(), mid));
  }
}

}  // namespace

ErrorSummary SummarizeErrors(const std::vector<double>& calibrated,
                             const std::vector<double>& truth) {
  ErrorSummary s;
  s.total = static_cast<int64_t>(truth.size());
  double rel = 0;
  std::vector<double> abs_errors;
  abs_errors.reserve(truth.size());
  for (size_t i = 0; i < truth.size(); ++i) {
    if (!std::isfinite(calibrated[i])) continue;
    const double e = std::abs(calibrated[i] - truth[i]);
    rel += e / std::abs(truth[i]);
    abs_errors.push_back(e);
  }
  if (!abs_errors.empty()) {
    s.avg_rel_error = rel / static_cast<double>(abs_errors.size());
  }
  Describe(&abs_errors, &s);
  return s;
}

ErrorSummary SummarizeAbsoluteErrors(const std::vector<double>& errors) {
  ErrorSummary s;
  s.total = static_cast<int64_t>(errors.size());
  s.avg_rel_error = std::numeric_limits<double>::quiet_NaN();
  std::vector<double> abs_errors;
  abs_errors.reserve(errors.size());
  for (double e : errors) {
    if (std::isfinite(e)) abs_errors.push_back(std::abs(e));
  }
  Describe(&abs_errors, &s);
  return s;
}

}  // namespace macrocal
