#include "faults/change_point.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

namespace macrocal::faults_internal {
namespace {

// Least squares of v on the columns [1, t, s]: the coefficients (empty
// when the design is singular).
Eigen::Vector3d Fit(const Eigen::MatrixXd& x, const Eigen::VectorXd& v,
                    bool* ok) {
  const Eigen::Matrix3d n = x.transpose() * x;
  Eigen::LDLT<Eigen::Matrix3d> ldlt(n);
  *ok = ldlt.info() == Eigen::Success && ldlt.isPositive() &&
        std::abs(ldlt.vectorD().minCoeff()) >
            1e-12 * std::max(1.0, ldlt.vectorD().maxCoeff());
  return *ok ? Eigen::Vector3d(ldlt.solve(x.transpose() * v))
             : Eigen::Vector3d::Zero();
}

}  // namespace

ChangeShares FitChanges(const std::vector<double>& t,
                        const std::vector<double>& y,
                        const std::vector<double>& r) {
  ChangeShares out;
  const size_t n = t.size();
  if (n < 6 || y.size() != n || r.size() != n) return out;
  std::vector<double> sorted = t;
  std::sort(sorted.begin(), sorted.end());
  const double t0 = sorted.front(), t1 = sorted.back();
  if (!(t1 > t0)) return out;
  const double scale = t1 - t0;  // times centred and scaled to [0, 1]
  Eigen::VectorXd ty(n), vy(n), vr(n);
  double total = 0;
  for (size_t i = 0; i < n; ++i) {
    ty[i] = (t[i] - t0) / scale;
    vy[i] = y[i];
    vr[i] = r[i];
    total += y[i] * y[i];
  }
  if (!(total > 0)) return out;
  // Candidate knots: quantiles of t between the 10th and 90th percentile.
  std::vector<double> knots;
  const size_t lo = n / 10, hi = n - 1 - n / 10;
  const size_t span = hi > lo ? hi - lo : 0;
  const size_t count = std::min<size_t>(kMaxKnots, span + 1);
  for (size_t k = 0; k < count; ++k) {
    const size_t idx = lo + (count > 1 ? k * span / (count - 1) : 0);
    const double knot = (sorted[idx] - t0) / scale;
    if (knots.empty() || knot > knots.back()) knots.push_back(knot);
  }
  Eigen::MatrixXd x(n, 3);
  x.col(0).setOnes();
  x.col(1) = ty;
  for (int kind = 0; kind < 2; ++kind) {
    ChangeFit& best = kind == 0 ? out.step : out.drift;
    for (double knot : knots) {
      for (size_t i = 0; i < n; ++i) {
        x(i, 2) = kind == 0 ? (ty[i] >= knot ? 1.0 : 0.0)
                            : std::max(0.0, ty[i] - knot);
      }
      bool ok = false;
      const Eigen::Vector3d b = Fit(x, vy, &ok);
      if (!ok) continue;
      const double rss = (vy - x * b).squaredNorm();
      const double share = 1 - rss / total;
      if (share > best.share) {
        best.share = share;
        best.knot = t0 + knot * scale;
        const Eigen::Vector3d br = Fit(x, vr, &ok);
        best.size = kind == 0 ? br[2] : br[2] * (1 - knot);
      }
    }
  }
  return out;
}

}  // namespace macrocal::faults_internal
