// Steps and drift in a device's residuals over time (fault kinds "step"
// and "drift"), for readings with an order column.
//
// With t the readings' times and y their standardised residuals, two
// free-knot regressions, each over up to kMaxKnots candidate knots τ
// between the 10th and 90th percentiles of t:
//   step   y ~ a + b·t + c·[t ≥ τ]        (a jump at τ)
//   drift  y ~ a + b·t + c·max(0, t − τ)  (a change of rate at τ)
// The line a + b·t is in both, so a constant offset or a constant rate
// (which a model's own parameters may have absorbed only in part) is not
// taken for either. Each returns the share of Σ y² it explains at its best
// knot, and the size of the change in the model's unit from the same
// regression on the raw residuals: the jump c, or the drift c·(t_end − τ)
// reached at the last reading.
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
  ChangeFit step, drift;
};

inline constexpr int kMaxKnots = 50;

// `t`, `y` (standardised) and `r` (residuals, model units) of one device,
// the same length; fewer than 6 readings or a constant t give zero shares.
ChangeShares FitChanges(const std::vector<double>& t,
                        const std::vector<double>& y,
                        const std::vector<double>& r);

}  // namespace macrocal::faults_internal

#endif  // MACROCAL_CORE_SRC_FAULTS_CHANGE_POINT_H_
