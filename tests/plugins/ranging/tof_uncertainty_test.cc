// Standard errors and covariances of a joint TOF fit, checked against an
// independent computation: the reported values are linear in the targets
// (true distances), x̂ = K b, so their covariance is s²·K W⁻¹ Kᵀ with K found
// column by column by refitting with one target moved. This covers the
// cofactor, the gauge (pinning or sum-to-zero projection) and the a
// posteriori scale without sharing any of the library's algebra.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <limits>
#include <random>

#include "macrocal/calibration.h"
#include "ranging/tof_model.h"
#include "ranging/tof_simulator.h"

namespace macrocal::ranging {
namespace {

using Slot = TofModel::Slot;

PairObservations SmallNetwork(uint64_t seed, bool weighted) {
  SimulationOptions so;
  so.layout = Layout::kGrid;
  so.grid_x = 4;
  so.grid_y = 3;
  so.seed = seed;
  Result<Simulation> sim = SimulateTof(so);
  EXPECT_TRUE(sim.ok());
  PairObservations obs = SimulationToObservations(*sim);
  if (weighted) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> w(0.5, 3.0);
    obs.weight.resize(obs.size());
    for (double& x : obs.weight) x = w(rng);
  }
  return obs;
}

CalibrationResult Fit(const TofModel& model, const PairObservations& obs,
                      GaugePolicy gauge) {
  CalibrationOptions o;
  o.gauge = gauge;
  o.uncertainty = UncertaintyMode::kOn;
  Result<CalibrationResult> r = Calibrate(model, obs, o);
  EXPECT_TRUE(r.ok()) << r.status().message();
  return std::move(r).value();
}

void ExpectMatchesLinearPropagation(GaugePolicy gauge, bool weighted) {
  const TofModel model({"m"});
  const PairObservations obs = SmallNetwork(7, weighted);
  const CalibrationResult fit = Fit(model, obs, gauge);
  ASSERT_TRUE(fit.uncertainty.available) << fit.uncertainty.skipped_because;
  const int32_t n = obs.devices.size();
  const int p = model.num_parameters();
  const auto& base = fit.values.raw();
  Eigen::MatrixXd k(n * p, obs.size());
  for (int64_t i = 0; i < obs.size(); ++i) {
    PairObservations moved = obs;
    moved.reference[i] += 1.0;
    const CalibrationResult r = Fit(model, moved, gauge);
    for (int j = 0; j < n * p; ++j) k(j, i) = r.values.raw()[j] - base[j];
  }
  Eigen::VectorXd inverse_weight(obs.size());
  for (int64_t i = 0; i < obs.size(); ++i) {
    inverse_weight(i) = 1.0 / obs.weight_of(i);
  }
  const double s2 = fit.statistics.reduced_chi2;
  const Eigen::MatrixXd cov =
      s2 * k * inverse_weight.asDiagonal() * k.transpose();
  const double top = cov.diagonal().maxCoeff();
  for (int32_t d = 0; d < n; ++d) {
    for (int a = 0; a < p; ++a) {
      const int ja = d * p + a;
      EXPECT_NEAR(fit.uncertainty.Sigma(d, a), std::sqrt(cov(ja, ja)),
                  1e-6 * std::sqrt(top))
          << obs.devices.name(d) << " slot " << a;
      for (int b = 0; b < p; ++b) {
        EXPECT_NEAR(fit.uncertainty.Covariance(d, a, b), cov(ja, d * p + b),
                    1e-6 * top)
            << obs.devices.name(d) << " slots " << a << "," << b;
      }
    }
  }
}

TEST(TofUncertainty, SumToZeroCovarianceMatchesLinearPropagation) {
  ExpectMatchesLinearPropagation(GaugePolicy::kSumToZero, false);
}

TEST(TofUncertainty, WeightedSumToZeroCovarianceMatchesLinearPropagation) {
  ExpectMatchesLinearPropagation(GaugePolicy::kSumToZero, true);
}

TEST(TofUncertainty, ReferenceGaugeCovarianceMatchesLinearPropagation) {
  ExpectMatchesLinearPropagation(GaugePolicy::kReference, true);
}

TEST(TofUncertainty, PinnedParametersHaveZeroSigmaInTheReferenceGauge) {
  const TofModel model({"m"});
  const PairObservations obs = SmallNetwork(3, false);
  const CalibrationResult fit = Fit(model, obs, GaugePolicy::kReference);
  ASSERT_TRUE(fit.uncertainty.available);
  int pinned = 0;
  for (int32_t d = 0; d < obs.devices.size(); ++d) {
    for (int s = 0; s < model.num_parameters(); ++s) {
      if (fit.values.status(d, s) == ParameterStatus::kGaugeFixed) {
        ++pinned;
        EXPECT_EQ(fit.uncertainty.Sigma(d, s), 0.0);
      } else {
        EXPECT_GT(fit.uncertainty.Sigma(d, s), 0.0);
      }
    }
  }
  EXPECT_EQ(pinned, 2);  // B_T and G_T of the reference transmitter
  EXPECT_NE(fit.uncertainty.scale.find("chi2/dof"), std::string::npos);
}

TEST(TofUncertainty, APrioriScaleUsesTheWeightsAsInverseVariances) {
  const TofModel model({"m"});
  const PairObservations obs = SmallNetwork(4, true);
  CalibrationOptions o;
  o.uncertainty = UncertaintyMode::kOn;
  const CalibrationResult post = *Calibrate(model, obs, o);
  o.weights_are_inverse_variances = true;
  const CalibrationResult prior = *Calibrate(model, obs, o);
  const double ratio = std::sqrt(post.statistics.reduced_chi2);
  for (int32_t d = 0; d < obs.devices.size(); ++d) {
    EXPECT_NEAR(post.uncertainty.Sigma(d, Slot::kRxGain),
                ratio * prior.uncertainty.Sigma(d, Slot::kRxGain),
                1e-9 * post.uncertainty.Sigma(d, Slot::kRxGain));
  }
  EXPECT_NE(prior.uncertainty.scale.find("a priori"), std::string::npos);
}

TEST(TofUncertainty, CorrelationOfABiasAndGainOfOneDeviceIsNegative) {
  // Distances are positive, so a device's bias and gain trade off.
  const TofModel model({"m"});
  const PairObservations obs = SmallNetwork(5, false);
  const CalibrationResult fit = Fit(model, obs, GaugePolicy::kReference);
  for (int32_t d = 0; d < obs.devices.size(); ++d) {
    if (fit.values.status(d, Slot::kRxBias) != ParameterStatus::kEstimated)
      continue;
    const double r =
        fit.uncertainty.Correlation(d, Slot::kRxBias, Slot::kRxGain);
    EXPECT_LT(r, 0.0);
    EXPECT_GE(r, -1.0);
    EXPECT_NEAR(fit.uncertainty.Correlation(d, Slot::kRxBias, Slot::kRxBias),
                1.0, 1e-12);
  }
}

TEST(TofUncertainty, OffMeansNoneComputed) {
  const TofModel model({"m"});
  CalibrationOptions o;
  o.uncertainty = UncertaintyMode::kOff;
  const CalibrationResult r = *Calibrate(model, SmallNetwork(2, false), o);
  EXPECT_FALSE(r.uncertainty.available);
  EXPECT_TRUE(r.uncertainty.sigma.empty());
}

}  // namespace
}  // namespace macrocal::ranging
