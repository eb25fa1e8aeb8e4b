// Advice for the notes of a fit (Fit, fit_request.h), from its residuals:
// heavy tails under least squares, and residuals that follow a diagnostic
// column of the data (DiagnosticColumn, model.h). Generic over models.
#ifndef MACROCAL_CORE_SRC_REQUESTS_FIT_ADVICE_H_
#define MACROCAL_CORE_SRC_REQUESTS_FIT_ADVICE_H_

#include <string>
#include <vector>

#include "macrocal/calibration.h"
#include "macrocal/dataset.h"
#include "macrocal/model.h"

namespace macrocal {

// Under the squared loss, when at least 5 and over 100 times as many
// residuals as a normal law gives lie beyond 5 robust σ (1.4826 × MAD) of
// their median: "... use --loss huber[ or --aggregate median]".
std::vector<std::string> HeavyTailAdvice(const std::vector<double>& residual,
                                         Loss loss, const std::string& unit,
                                         bool pairs);

// Pair models: for each of `columns` the file has, the advice when its 5th
// to 95th percentile span at least its wide_spread and its Spearman rank
// correlation with the residuals is at least 0.3 in size. Nothing after
// aggregation (rows are no longer the file's).
std::vector<std::string> DiagnosticAdvice(
    const Dataset& data, const std::vector<double>& residual,
    const std::vector<DiagnosticColumn>& columns);

// Spearman's rank correlation of x and y (ties: mean ranks); NaN when
// either is constant or n < 3.
double SpearmanCorrelation(const std::vector<double>& x,
                           const std::vector<double>& y);

}  // namespace macrocal

#endif  // MACROCAL_CORE_SRC_REQUESTS_FIT_ADVICE_H_
