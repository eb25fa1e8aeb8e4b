#include "clock/clock_comparison.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>

namespace macrocal::clock {

SyncErrorSummary Summarize(const std::vector<double>& errors) {
  SyncErrorSummary s;
  s.total = static_cast<int64_t>(errors.size());
  std::vector<double> a;
  double sum = 0, sum2 = 0;
  for (double e : errors) {
    if (!std::isfinite(e)) continue;
    a.push_back(std::abs(e));
    sum += std::abs(e);
    sum2 += e * e;
  }
  s.evaluated = static_cast<int64_t>(a.size());
  if (a.empty()) return s;
  const double n = static_cast<double>(a.size());
  s.mean_abs = sum / n;
  s.rms = std::sqrt(sum2 / n);
  std::sort(a.begin(), a.end());
  // Nearest-rank 95th percentile.
  const size_t rank = static_cast<size_t>(std::ceil(0.95 * n));
  s.p95 = a[std::max<size_t>(rank, 1) - 1];
  s.max_abs = a.back();
  return s;
}

Result<ClockComparison> CompareClockStrategies(
    const ClockModel& model, const Receptions& r,
    const ClockComparisonOptions& options) {
  if (!(options.train_fraction > 0 && options.train_fraction < 1)) {
    return InvalidArgument("the training fraction must be in (0, 1)");
  }
  Result<std::vector<int64_t>> centres = model.CentresFor(r.receivers);
  if (!centres.ok()) return centres.status();
  // Seeded split of the events.
  std::vector<int32_t> order(r.num_events());
  std::iota(order.begin(), order.end(), 0);
  std::mt19937_64 rng(options.seed);
  std::shuffle(order.begin(), order.end(), rng);
  const auto num_train = static_cast<size_t>(
      std::llround(options.train_fraction * static_cast<double>(order.size())));
  std::vector<uint8_t> train(r.num_events(), 0), test(r.num_events(), 0);
  for (size_t k = 0; k < order.size(); ++k) {
    (k < num_train ? train : test)[order[k]] = 1;
  }
  ClockComparison out;
  out.train_events = static_cast<int32_t>(num_train);
  out.heldout_events = static_cast<int32_t>(order.size() - num_train);
  const ClockPairs train_pairs = ReceptionsToPairs(r, *centres, train);
  const ClockPairs test_pairs = ReceptionsToPairs(r, *centres, test);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (Strategy strategy : options.strategies) {
    StrategyComparison sc;
    sc.strategy = strategy;
    ClockFitOptions fo = options.fit;
    fo.strategy = strategy;
    Result<ClockFit> fit = FitClocks(model, train_pairs, fo);
    if (!fit.ok()) {
      sc.ok = false;
      sc.message = fit.status().message();
      out.strategies.push_back(std::move(sc));
      continue;
    }
    sc.fit = std::move(fit).value();
    sc.train = Summarize(model.Calibrate(train_pairs.pairs, sc.fit.values));
    sc.heldout = Summarize(model.Calibrate(test_pairs.pairs, sc.fit.values));
    if (r.has_truth()) {
      // e_i = global_i − truth = (t_i − truth) + correction_i, then the
      // best affine gauge map e ≈ α + β'·(truth − epoch) is removed.
      const ParameterValues& v = sc.fit.values;
      std::vector<int64_t> rows;
      std::vector<double> e, x;
      const int64_t epoch = (*centres)[0];
      for (int64_t i = 0; i < r.size(); ++i) {
        const int32_t d = r.receiver[i];
        if (!test[r.event[i]] || !v.usable(d, ClockModel::kOffset) ||
            !v.usable(d, ClockModel::kSkew)) {
          continue;
        }
        rows.push_back(i);
        e.push_back(r.time[i].Minus(r.truth[i]) +
                    CorrectionAt(v, d, (*centres)[d], r.time[i]));
        x.push_back(r.truth[i].Minus(epoch));
      }
      sc.clock_rms.assign(r.receivers.size(), nan);
      sc.clock_mean.assign(r.receivers.size(), nan);
      sc.clock_count.assign(r.receivers.size(), 0);
      if (rows.size() >= 2) {
        const Eigen::Index m = static_cast<Eigen::Index>(rows.size());
        Eigen::MatrixXd a(m, 2);
        Eigen::VectorXd b(m);
        double xs = 0;
        for (double xi : x) xs = std::max(xs, std::abs(xi));
        if (xs == 0) xs = 1;
        for (Eigen::Index k = 0; k < m; ++k) {
          a(k, 0) = 1;
          a(k, 1) = x[static_cast<size_t>(k)] / xs;
          b(k) = e[static_cast<size_t>(k)];
        }
        const Eigen::VectorXd coef = a.colPivHouseholderQr().solve(b);
        const Eigen::VectorXd res = b - a * coef;
        std::vector<double> sum2(r.receivers.size(), 0.0);
        std::vector<double> sum1(r.receivers.size(), 0.0);
        double all2 = 0;
        for (Eigen::Index k = 0; k < m; ++k) {
          const int32_t d = r.receiver[rows[static_cast<size_t>(k)]];
          sum2[d] += res(k) * res(k);
          sum1[d] += res(k);
          ++sc.clock_count[d];
          all2 += res(k) * res(k);
        }
        for (int32_t d = 0; d < r.receivers.size(); ++d) {
          if (sc.clock_count[d] > 0) {
            const double cnt = static_cast<double>(sc.clock_count[d]);
            sc.clock_rms[d] = std::sqrt(sum2[d] / cnt);
            sc.clock_mean[d] = sum1[d] / cnt;
          }
        }
        sc.truth_rms = std::sqrt(all2 / static_cast<double>(m));
        double bias2 = 0, clocks = 0;
        for (int32_t d = 0; d < r.receivers.size(); ++d) {
          if (sc.clock_count[d] == 0) continue;
          bias2 += sc.clock_mean[d] * sc.clock_mean[d];
          clocks += 1;
        }
        sc.bias_rms = clocks > 0 ? std::sqrt(bias2 / clocks) : 0.0;
      }
    }
    out.strategies.push_back(std::move(sc));
  }
  return out;
}

}  // namespace macrocal::clock
