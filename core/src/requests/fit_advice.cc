#include "requests/fit_advice.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <string>

#include "macrocal/number_format.h"

namespace macrocal {
namespace {

double Median(std::vector<double> v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  const size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid),
                   v.end());
  double m = v[mid];
  if (v.size() % 2 == 0) {
    m = 0.5 *
        (m + *std::max_element(v.begin(),
                               v.begin() + static_cast<std::ptrdiff_t>(mid)));
  }
  return m;
}

// The value at fraction q of the sorted values (nearest rank).
double Quantile(const std::vector<double>& sorted, double q) {
  const size_t k = static_cast<size_t>(
      std::llround(q * static_cast<double>(sorted.size() - 1)));
  return sorted[k];
}

std::vector<double> Ranks(const std::vector<double>& v) {
  std::vector<size_t> order(v.size());
  std::iota(order.begin(), order.end(), size_t{0});
  std::stable_sort(order.begin(), order.end(),
                   [&v](size_t a, size_t b) { return v[a] < v[b]; });
  std::vector<double> rank(v.size());
  for (size_t i = 0; i < order.size();) {
    size_t j = i;
    while (j + 1 < order.size() && v[order[j + 1]] == v[order[i]]) ++j;
    const double mean = 0.5 * static_cast<double>(i + j) + 1.0;
    for (size_t k = i; k <= j; ++k) rank[order[k]] = mean;
    i = j + 1;
  }
  return rank;
}

}  // namespace

double SpearmanCorrelation(const std::vector<double>& x,
                           const std::vector<double>& y) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  if (x.size() != y.size() || x.size() < 3) return nan;
  const std::vector<double> rx = Ranks(x), ry = Ranks(y);
  const double n = static_cast<double>(x.size());
  const double mean = 0.5 * (n + 1);
  double sxy = 0, sxx = 0, syy = 0;
  for (size_t i = 0; i < rx.size(); ++i) {
    const double a = rx[i] - mean, b = ry[i] - mean;
    sxy += a * b;
    sxx += a * a;
    syy += b * b;
  }
  if (sxx <= 0 || syy <= 0) return nan;
  return sxy / std::sqrt(sxx * syy);
}

std::vector<std::string> HeavyTailAdvice(const std::vector<double>& residual,
                                         Loss loss, const std::string& unit,
                                         bool pairs) {
  if (loss != Loss::kSquared) return {};
  std::vector<double> r;
  for (double x : residual) {
    if (std::isfinite(x)) r.push_back(x);
  }
  if (r.size() < 50) return {};
  const double median = Median(r);
  std::vector<double> deviation(r.size());
  for (size_t i = 0; i < r.size(); ++i) deviation[i] = std::abs(r[i] - median);
  const double sigma = 1.482602218505602 * Median(deviation);
  if (!(sigma > 0)) return {};
  int64_t beyond = 0;
  for (double d : deviation) beyond += d > 5 * sigma;
  // P(|z| > 5) for a normal law.
  const double expected = static_cast<double>(r.size()) * 5.733031438470704e-7;
  if (beyond < 5 || static_cast<double>(beyond) < 100 * expected) return {};
  return {"the residuals are heavy-tailed: " + std::to_string(beyond) + " of " +
          std::to_string(r.size()) +
          " lie beyond 5 robust standard deviations (1.4826 × MAD = " +
          FormatSignificant(sigma, 4) + " " + unit +
          ") of their median, where a normal law gives " +
          FormatSignificant(expected, 2) +
          ": a few gross errors pull a least-squares fit; use --loss huber" +
          (pairs ? " or --aggregate median" : "")};
}

std::vector<std::string> DiagnosticAdvice(
    const Dataset& data, const std::vector<double>& residual,
    const std::vector<DiagnosticColumn>& columns) {
  std::vector<std::string> notes;
  if (data.kind != ObservationKind::kPairs) return notes;
  const PairObservations& obs = data.pairs;
  for (size_t k = 0; k < columns.size() && k < data.diagnostics.size(); ++k) {
    const std::vector<double>& column = data.diagnostics[k];
    if (column.empty()) continue;
    std::vector<double> x, y;
    for (int64_t i = 0;
         i < obs.size() && i < static_cast<int64_t>(residual.size()); ++i) {
      const int64_t row = obs.input_row[i];
      if (row < 0 || row >= static_cast<int64_t>(column.size())) continue;
      const double v = column[static_cast<size_t>(row)];
      const double r = residual[static_cast<size_t>(i)];
      if (!std::isfinite(v) || !std::isfinite(r)) continue;
      x.push_back(v);
      y.push_back(r);
    }
    if (x.size() < 20) continue;
    std::vector<double> sorted = x;
    std::sort(sorted.begin(), sorted.end());
    const double low = Quantile(sorted, 0.05), high = Quantile(sorted, 0.95);
    if (high - low < columns[k].wide_spread) continue;
    const double rho = SpearmanCorrelation(x, y);
    if (!(std::abs(rho) >= 0.3)) continue;
    std::string advice = columns[k].advice;
    const std::string spread =
        FormatSignificant(low, 4) + " to " + FormatSignificant(high, 4) + " " +
        columns[k].unit + " (5th to 95th percentile; Spearman rho " +
        FormatSignificant(rho, 2) + " with the residuals)";
    const size_t at = advice.find("{spread}");
    if (at != std::string::npos) advice.replace(at, 8, spread);
    notes.push_back(advice);
  }
  return notes;
}

}  // namespace macrocal
