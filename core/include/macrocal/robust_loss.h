// Robust losses for iteratively reweighted least squares (IRLS).
//
// Each observation's residual r is standardised by a robust scale
// s = MAD / 0.6745 (the median absolute deviation of all residuals about their
// median, rescaled to σ for Gaussian data) and weighted by ψ(u)/u, u = r/s:
//
//   huber   w = 1 for |u| ≤ k, k/|u| beyond            k = 1.345
//   cauchy  w = 1 / (1 + (u/c)²)                       c = 2.385
//   tukey   w = (1 − (u/c)²)² for |u| < c, 0 beyond    c = 4.685
//
// The constants give 95 % efficiency on Gaussian data (MATLAB robustfit's
// defaults). Tukey's loss is not convex: its iterations start from the Huber
// solution.
#ifndef MACROCAL_ROBUST_LOSS_H_
#define MACROCAL_ROBUST_LOSS_H_

#include <string_view>
#include <vector>

#include "macrocal/status.h"

namespace macrocal {

enum class Loss { kSquared, kHuber, kCauchy, kTukey };

const char* ToString(Loss loss);
Result<Loss> ParseLoss(std::string_view name);
// The default tuning constant of each loss (0 for squared).
double DefaultTuning(Loss loss);
// IRLS weight ψ(u)/u of a standardised residual u.
double RobustWeight(Loss loss, double u, double tuning);
// MAD / 0.6745 of the finite values (0 when there are none).
double RobustScale(const std::vector<double>& residuals);

}  // namespace macrocal

#endif  // MACROCAL_ROBUST_LOSS_H_
