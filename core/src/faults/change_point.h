// Steps and drift in a device's residuals over time (fault kinds "step"
// and "drift"), for readings with an order column.
//
// With t the readings' times, x their raw values and y their standardised
// residuals, two free-knot regressions, each over up to kMaxKnots candidate
// knots τ between the 10th and 90th percentiles of t:
//   step   y ~ a + b·t + g·x + c·[t ≥ τ]        (a jump at τ)
//   drift  y ~ a + b·t + g·x + c·max(0, t − τ)  (a change of rate at τ)
// The base a + b·t + g·x is in both: a device's own offset, rate or gain
// have absorbed part of any change, and what remains of it is the change
// less its projection on those directions (the raw value may be the time
// itself: the design is solved rank-revealing). Each returns the share of
// Σ y² it explains at its best knot, and the size of the change in the
// model's unit from the same regression on the raw residuals: the jump c,
// or the drift c·(t_end − τ) reached at the last reading.
#ifndef MACROCAL_CORE_SRC_FAULTS_CHANGE_POINT_H_
#define MACROCAL_CORE_SRC_FAULTS_CHANGE_POINT_H_

#include <vector>

namespace macrocal::faults_internal {

struct ChangeFit {
  double share = 0;  // of Σ y² explained
  double knot = 0;   // τ, in the unit of t
  double size = 0;   // model units (see above)
};

struct ChangeShares {
  double base_share = 0;  // of a + b·t + g·x alone
  ChangeFit step, drift;
};

inline constexpr int kMaxKnots = 50;

// `t`, `raw`, `y` (standardised) and `r` (residuals, model units) of one
// device, the same length; fewer than 6 readings or a constant t give zero
// shares.
ChangeShares FitChanges(const std::vector<double>& t,
                        const std::vector<double>& raw,
                        const std::vector<double>& y,
                        const std::vector<double>& r);

}  // namespace macrocal::faults_internal

#endif  // MACROCAL_CORE_SRC_FAULTS_CHANGE_POINT_H_
