#include "faults/change_point.h"

#include <Eigen/Dense>
#include <Eigen/QR>
#include <algorithm>
#include <cmath>

namespace macrocal::faults_internal {
namespace {

// Σ (v − fit)² of v on the columns of x, rank-revealing (x may be
// rank-deficient: a reading that is itself the time), and the coefficients.
double Residual(const Eigen::MatrixXd& x, const Eigen::VectorXd& v,
                Eigen::VectorXd* coefficients) {
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(x);
  qr.setThreshold(1e-10);
  *coefficients = qr.solve(v);
  return (v - x * *coefficients).squaredNorm();
}

}  // namespace

ChangeShares FitChanges(const std::vector<double>& t,
                        const std::vector<double>& raw,
                        const std::vector<double>& y,
                        const std::vector<double>& r) {
  ChangeShares out;
  const size_t n = t.size();
  if (n < 6 || y.size() != n || r.size() != n || raw.size() != n) return out;
  std::vector<double> sorted = t;
  std::sort(sorted.begin(), sorted.end());
  const double t0 = sorted.front(), t1 = sorted.back();
  if (!(t1 > t0)) return out;
  const double scale = t1 - t0;  // times scaled to [0, 1]
  double raw_lo = raw[0], raw_hi = raw[0];
  for (double v : raw) {
    raw_lo = std::min(raw_lo, v);
    raw_hi = std::max(raw_hi, v);
  }
  const double raw_scale = raw_hi > raw_lo ? raw_hi - raw_lo : 1.0;
  Eigen::VectorXd ty(n), vy(n), vr(n);
  Eigen::MatrixXd x(n, 4);
  double total = 0;
  for (size_t i = 0; i < n; ++i) {
    ty[i] = (t[i] - t0) / scale;
    vy[i] = y[i];
    vr[i] = r[i];
    total += y[i] * y[i];
    x(static_cast<Eigen::Index>(i), 0) = 1;
    x(static_cast<Eigen::Index>(i), 1) = ty[i];
    x(static_cast<Eigen::Index>(i), 2) = (raw[i] - raw_lo) / raw_scale;
  }
  if (!(total > 0)) return out;
  Eigen::VectorXd b;
  out.base_share = 1 - Residual(x.leftCols(3), vy, &b) / total;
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
  for (int kind = 0; kind < 2; ++kind) {
    ChangeFit& best = kind == 0 ? out.step : out.drift;
    for (double knot : knots) {
      for (Eigen::Index i = 0; i < x.rows(); ++i) {
        x(i, 3) = kind == 0 ? (ty[i] >= knot ? 1.0 : 0.0)
                            : std::max(0.0, ty[i] - knot);
      }
      const double share = 1 - Residual(x, vy, &b) / total;
      if (share > best.share) {
        best.share = share;
        best.knot = t0 + knot * scale;
        Residual(x, vr, &b);
        best.size = kind == 0 ? b[3] : b[3] * (1 - knot);
      }
    }
  }
  return out;
}

}  // namespace macrocal::faults_internal
