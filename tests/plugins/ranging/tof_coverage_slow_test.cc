// Monte Carlo check of the reported standard errors (labelled slow): over
// repeated simulations with Gaussian noise the true parameters — in the
// gauge the fit reports, found by fitting the noise-free data — must fall
// inside value ± 1.96 σ about 95 % of the time, for both gauges, with the a
// posteriori scale (σ from the residuals) and the a priori one (weights are
// known inverse variances).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "macrocal/calibration.h"
#include "ranging/tof_model.h"

namespace macrocal::ranging {
namespace {

struct Network {
  PairObservations observations;  // targets noise-free
  std::vector<double> noise_sigma;
};

// 16 devices, every directed pair twice, eq. (7) exactly; noise σ per row
// between 2 and 8 cm.
Network MakeNetwork(uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> bias(-20, 20), gain(0.4, 0.6),
      measured(100, 600), sigma(2, 8);
  const int n = 16;
  std::vector<double> bt(n), br(n), gt(n), gr(n);
  for (int d = 0; d < n; ++d) {
    bt[d] = bias(rng);
    br[d] = bias(rng);
    gt[d] = gain(rng);
    gr[d] = gain(rng);
  }
  Network net;
  PairObservations& obs = net.observations;
  for (int d = 0; d < n; ++d) obs.devices.Intern("n" + std::to_string(d));
  for (int rep = 0; rep < 2; ++rep) {
    for (int t = 0; t < n; ++t) {
      for (int r = 0; r < n; ++r) {
        if (t == r) continue;
        const double m = measured(rng);
        obs.source.push_back(t);
        obs.target.push_back(r);
        obs.value.push_back(m);
        obs.reference.push_back(bt[t] + br[r] + (gt[t] + gr[r]) * m);
        const double s = sigma(rng);
        net.noise_sigma.push_back(s);
        obs.weight.push_back(1.0 / (s * s));
        obs.input_row.push_back(obs.size() - 1);
      }
    }
  }
  return net;
}

double Coverage(GaugePolicy gauge, bool a_priori, int repetitions) {
  const TofModel model({"cm"});
  const Network net = MakeNetwork(11);
  CalibrationOptions o;
  o.gauge = gauge;
  o.uncertainty = UncertaintyMode::kOn;
  o.weights_are_inverse_variances = a_priori;
  const CalibrationResult truth = *Calibrate(model, net.observations, o);
  std::mt19937_64 rng(99);
  std::normal_distribution<double> normal(0.0, 1.0);
  int64_t inside = 0, total = 0;
  for (int k = 0; k < repetitions; ++k) {
    PairObservations noisy = net.observations;
    for (int64_t i = 0; i < noisy.size(); ++i) {
      noisy.reference[i] += net.noise_sigma[i] * normal(rng);
    }
    Result<CalibrationResult> fit = Calibrate(model, noisy, o);
    EXPECT_TRUE(fit.ok() && fit->uncertainty.available);
    for (int32_t d = 0; d < noisy.devices.size(); ++d) {
      for (int s = 0; s < model.num_parameters(); ++s) {
        const double sigma = fit->uncertainty.Sigma(d, s);
        if (!(sigma > 0)) continue;
        ++total;
        inside += std::abs(fit->values.value(d, s) -
                           truth.values.value(d, s)) <= 1.96 * sigma;
      }
    }
  }
  const double coverage =
      static_cast<double>(inside) / static_cast<double>(total);
  std::printf("coverage of value ± 1.96 sigma: %.4f (%lld intervals)\n",
              coverage, static_cast<long long>(total));
  return coverage;
}

// 2000 repetitions × 62–64 parameters; the binomial spread of one
// parameter's coverage is ±0.5 %, the pooled one smaller (the parameters are
// correlated, so the bound is kept at ±1 %).
TEST(TofCoverageMonteCarlo, SumToZeroAPosteriori) {
  const double c = Coverage(GaugePolicy::kSumToZero, false, 2000);
  EXPECT_NEAR(c, 0.95, 0.01) << "coverage " << c;
}

TEST(TofCoverageMonteCarlo, ReferenceAPosteriori) {
  const double c = Coverage(GaugePolicy::kReference, false, 2000);
  EXPECT_NEAR(c, 0.95, 0.01) << "coverage " << c;
}

TEST(TofCoverageMonteCarlo, SumToZeroAPriori) {
  const double c = Coverage(GaugePolicy::kSumToZero, true, 2000);
  EXPECT_NEAR(c, 0.95, 0.01) << "coverage " << c;
}

}  // namespace
}  // namespace macrocal::ranging
