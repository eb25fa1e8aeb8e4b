#include "faults/fault_statistics.h"

#include <algorithm>
#include <boost/math/distributions/chi_squared.hpp>
#include <boost/math/distributions/normal.hpp>
#include <cmath>
#include <limits>

#include "faults/change_point.h"

namespace macrocal::faults_internal {
namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
// The MAD of a standard normal is 1/1.4826 of its σ.
constexpr double kMadToSigma = 1.482602218505602;

double Median(std::vector<double> v) {
  if (v.empty()) return kNan;
  const size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid),
                   v.end());
  const double upper = v[mid];
  if (v.size() % 2 == 1) return upper;
  const double lower = *std::max_element(
      v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid));
  return 0.5 * (lower + upper);
}

}  // namespace

double ChiSquaredUpperTail(double x, double dof) {
  if (!(dof > 0) || !std::isfinite(x)) return x > 0 ? 0.0 : 1.0;
  if (x <= 0) return 1.0;
  return boost::math::cdf(
      boost::math::complement(boost::math::chi_squared_distribution<>(dof), x));
}

double NormalTwoSidedTail(double z) {
  if (!std::isfinite(z)) return 0.0;
  return 2 * boost::math::cdf(boost::math::complement(
                 boost::math::normal_distribution<>(), std::abs(z)));
}

double SidakLevel(double alpha, int64_t tests) {
  if (tests <= 1) return alpha;
  return -std::expm1(std::log1p(-alpha) / static_cast<double>(tests));
}

double NormalTwoSidedQuantile(double level) {
  return boost::math::quantile(
      boost::math::complement(boost::math::normal_distribution<>(), level / 2));
}

RoundTests TestRound(const RoundResiduals& round, const FaultOptions& options,
                     bool a_priori) {
  RoundTests t;
  const size_t n = round.residual.size();
  t.w.assign(n, kNan);
  t.redundancy.assign(n, kNan);
  t.testable.assign(n, 0);
  std::vector<double> u(n, kNan), abs_u;
  double rss = 0;
  for (size_t i = 0; i < n; ++i) {
    if (!std::isfinite(round.residual[i])) continue;
    rss += round.weight[i] * round.residual[i] * round.residual[i];
    t.redundancy[i] = std::max(0.0, 1 - round.leverage[i]);
    if (t.redundancy[i] < options.min_redundancy) continue;
    t.testable[i] = 1;
    ++t.num_testable;
    u[i] = round.residual[i] * std::sqrt(round.weight[i] / t.redundancy[i]);
    abs_u.push_back(std::abs(u[i]));
  }
  double sigma = 1;
  t.global.sigma_source = "a priori (the weights are inverse variances)";
  if (!a_priori) {
    sigma = kMadToSigma * Median(abs_u);
    t.global.sigma_source =
        "estimated robustly (1.4826 x the median |standardised residual|)";
  }
  if (!(sigma > 0) || !std::isfinite(sigma)) sigma = 1;
  t.global.sigma = sigma;
  t.global.dof = round.dof;
  t.global.chi2 = rss / (sigma * sigma);
  t.global.p_value =
      ChiSquaredUpperTail(t.global.chi2, static_cast<double>(round.dof));
  t.global.passed = t.global.p_value >= options.alpha;
  t.reading_level = SidakLevel(options.alpha, t.num_testable);
  t.reading_threshold = NormalTwoSidedQuantile(t.reading_level);
  for (size_t i = 0; i < n; ++i) {
    if (t.testable[i]) t.w[i] = u[i] / sigma;
  }
  return t;
}

DeviceTest TestDeviceRole(const DeviceRole& role, const RoundResiduals& round,
                          const RoundTests& tests,
                          const std::vector<double>& raw,
                          const std::vector<double>& time, bool stuck) {
  DeviceTest d;
  std::vector<double> w, r, x, times;
  for (int64_t i : role.readings) {
    if (!tests.testable[i]) continue;
    w.push_back(tests.w[i]);
    r.push_back(round.residual[i]);
    x.push_back(raw.empty() ? 0.0 : raw[i]);
    if (!time.empty()) times.push_back(time[i]);
  }
  const double n = static_cast<double>(w.size());
  d.readings = static_cast<int64_t>(w.size());
  if (w.empty()) return d;
  double t = 0, sum_w = 0, mean_x = 0, mean_r = 0;
  for (size_t k = 0; k < w.size(); ++k) {
    t += w[k] * w[k];
    sum_w += w[k];
    mean_x += x[k] / n;
    mean_r += r[k] / n;
  }
  d.statistic = t;
  d.p_value = ChiSquaredUpperTail(t, n);
  // Shares of Σ w² explained by a constant (bias) and by a line in the raw
  // value (gain), and carried by the largest fifth of the readings.
  const double bias_share = t > 0 ? sum_w * sum_w / n / t : 0;
  double sxx = 0, sxw = 0, sxr = 0;
  for (size_t k = 0; k < w.size(); ++k) {
    sxx += (x[k] - mean_x) * (x[k] - mean_x);
    sxw += (x[k] - mean_x) * (w[k] - sum_w / n);
    sxr += (x[k] - mean_x) * (r[k] - mean_r);
  }
  const double gain_share = sxx > 0 && t > 0 ? sxw * sxw / sxx / t : 0;
  std::vector<size_t> order(w.size());
  for (size_t k = 0; k < order.size(); ++k) order[k] = k;
  std::sort(order.begin(), order.end(),
            [&](size_t a, size_t b) { return w[a] * w[a] > w[b] * w[b]; });
  const size_t top = std::max<size_t>(1, (w.size() + 4) / 5);
  double top_t = 0, top_r = 0;
  int positive = 0;
  for (size_t k = 0; k < top; ++k) {
    top_t += w[order[k]] * w[order[k]];
    top_r += r[order[k]] / static_cast<double>(top);
    positive += w[order[k]] > 0;
  }
  const bool one_sided = positive == static_cast<int>(top) || positive == 0;
  double rms = 0;
  for (double v : r) rms += v * v / n;
  rms = std::sqrt(rms);
  // Pair models: a role whose every reading is the same value while its
  // partners and references vary (event models find it before any test).
  const bool constant =
      x.size() >= 3 && !raw.empty() &&
      std::all_of(x.begin(), x.end(), [&](double v) { return v == x[0]; });
  if (stuck || constant) {
    d.kind = "stuck";
    d.effect = mean_r;
  } else if (top >= kOneSided && top_t > 0.5 * t && one_sided &&
             bias_share < 0.8) {
    // The largest fifth of one sign, carrying most of Σ w².
    d.kind = "outliers";
    d.effect = top_r;
  } else if (!times.empty() && [&] {
               // A step or a drift: explains most of Σ w², and at least
               // half of what a constant, a rate and a gain leave.
               const ChangeShares c = FitChanges(times, x, w, r);
               const bool step = c.step.share >= c.drift.share;
               const ChangeFit& best = step ? c.step : c.drift;
               if (best.share < 0.5 ||
                   best.share - c.base_share < 0.5 * (1 - c.base_share)) {
                 return false;
               }
               d.kind = step ? "step" : "drift";
               d.effect = best.size;
               return true;
             }()) {
  } else if (bias_share >= 0.5) {
    d.kind = "bias";
    d.effect = mean_r;
  } else if (gain_share >= 0.5) {
    d.kind = "gain";
    d.effect = sxr / sxx;
  } else {
    d.kind = "noise";
    d.effect = rms;
  }
  return d;
}

}  // namespace macrocal::faults_internal
