#include "macrocal/metrics.h"

#include <algorithm>
#include <cmath>

namespace macrocal {

ErrorSummary SummarizeErrors(const std::vector<double>& calibrated,
                             const std::vector<double>& truth) {
  ErrorSummary s;
  s.total = static_cast<int64_t>(truth.size());
  double rel = 0, sq = 0;
  std::vector<double> abs_errors;
  abs_errors.reserve(truth.size());
  for (size_t i = 0; i < truth.size(); ++i) {
    if (!std::isfinite(calibrated[i])) continue;
    const double e = std::abs(calibrated[i] - truth[i]);
    rel += e / std::abs(truth[i]);
    sq += e * e;
    s.max_abs_error = std::max(s.max_abs_error, e);
    abs_errors.push_back(e);
  }
  s.evaluated = static_cast<int64_t>(abs_errors.size());
  if (s.evaluated > 0) {
    const double n = static_cast<double>(s.evaluated);
    s.avg_rel_error = rel / n;
    s.rmse = std::sqrt(sq / n);
    const size_t half = abs_errors.size() / 2;
    auto mid = abs_errors.begin() + static_cast<std::ptrdiff_t>(half);
    std::nth_element(abs_errors.begin(), mid, abs_errors.end());
    s.median_abs_error = *mid;
    if (abs_errors.size() % 2 == 0) {  // mean of the two middle values
      s.median_abs_error = 0.5 * (s.median_abs_error +
                                  *std::max_element(abs_errors.begin(), mid));
    }
  }
  return s;
}

}  // namespace macrocal
