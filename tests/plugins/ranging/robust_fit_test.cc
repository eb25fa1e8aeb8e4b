// Robust losses keep the joint TOF fit where least squares is pulled away by
// outliers: testbed data that follow eq. (7) plus 0.5 cm Gaussian noise, with
// 5 % of the readings corrupted (a late echo: 40 % too long), as a blocked
// line of sight would do.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "macrocal/calibration.h"
#include "macrocal/metrics.h"
#include "ranging/tof_model.h"
#include "ranging/tof_simulator.h"

namespace macrocal::ranging {
namespace {

struct Corrupted {
  PairObservations obs;
  std::vector<uint8_t> outlier;
};

Corrupted MakeCorrupted(uint64_t seed) {
  SimulationOptions so;
  so.noise_free = true;
  so.seed = seed;
  Corrupted c;
  c.obs = SimulationToObservations(*SimulateTof(so));
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::normal_distribution<double> noise(0, 0.5);
  c.outlier.assign(c.obs.size(), 0);
  for (int64_t i = 0; i < c.obs.size(); ++i) {
    c.obs.value[i] += noise(rng);
    if (u(rng) < 0.05) {
      c.obs.value[i] *= 1.4;
      c.outlier[i] = 1;
    }
  }
  return c;
}

// Error of the calibrated distance on the clean observations only.
double CleanError(const TofModel& model, const Corrupted& c,
                  const CalibrationResult& r) {
  const std::vector<double> calibrated = model.Calibrate(c.obs, r.values);
  std::vector<double> pred, truth;
  for (int64_t i = 0; i < c.obs.size(); ++i) {
    if (c.outlier[i]) continue;
    pred.push_back(calibrated[i]);
    truth.push_back(c.obs.reference[i]);
  }
  return SummarizeErrors(pred, truth).avg_rel_error;
}

TEST(RobustFit, RobustLossesIgnoreOutliersLeastSquaresDoesNot) {
  TofModel model({"cm"});
  for (uint64_t seed : {1, 2, 3}) {
    const Corrupted c = MakeCorrupted(seed);
    CalibrationOptions o;
    Result<CalibrationResult> ls = Calibrate(model, c.obs, o);
    ASSERT_TRUE(ls.ok());
    const double ls_error = CleanError(model, c, *ls);
    EXPECT_GT(ls_error, 0.01) << "least squares is pulled by the outliers";
    EXPECT_EQ(ls->statistics.irls_iterations, 0);
    for (Loss loss : {Loss::kHuber, Loss::kCauchy, Loss::kTukey}) {
      o.loss = loss;
      Result<CalibrationResult> robust = Calibrate(model, c.obs, o);
      ASSERT_TRUE(robust.ok()) << robust.status().message();
      const double error = CleanError(model, c, *robust);
      EXPECT_LT(error, ls_error / 3) << ToString(loss) << " seed " << seed;
      EXPECT_GT(robust->statistics.irls_iterations, 0);
      // The corrupted observations end with small weights.
      double outlier_weight = 0, clean_weight = 0;
      int64_t n_out = 0, n_clean = 0;
      for (int64_t i = 0; i < c.obs.size(); ++i) {
        (c.outlier[i] ? outlier_weight : clean_weight) +=
            robust->robust_weight[i];
        ++(c.outlier[i] ? n_out : n_clean);
      }
      EXPECT_LT(outlier_weight / static_cast<double>(n_out), 0.3)
          << ToString(loss);
      EXPECT_GT(clean_weight / static_cast<double>(n_clean), 0.8)
          << ToString(loss);
    }
  }
}

TEST(RobustFit, ResidualsAreReportedForEveryObservation) {
  const Corrupted c = MakeCorrupted(4);
  TofModel model({"cm"});
  CalibrationOptions o;
  o.loss = Loss::kHuber;
  Result<CalibrationResult> r = Calibrate(model, c.obs, o);
  ASSERT_TRUE(r.ok());
  ASSERT_EQ(r->residual.size(), static_cast<size_t>(c.obs.size()));
  const std::vector<double> calibrated = model.Calibrate(c.obs, r->values);
  for (int64_t i = 0; i < c.obs.size(); ++i) {
    EXPECT_NEAR(r->residual[i], calibrated[i] - c.obs.reference[i], 1e-9);
  }
}

TEST(RobustFit, SimulatorInjectsOutliersWithoutChangingTheCleanRows) {
  SimulationOptions so;
  so.seed = 4;
  const Simulation clean = *SimulateTof(so);
  so.outlier_fraction = 0.05;
  so.outlier_factor = 1.5;
  const Simulation dirty = *SimulateTof(so);
  ASSERT_EQ(clean.rows.size(), dirty.rows.size());
  int64_t outliers = 0;
  for (size_t i = 0; i < clean.rows.size(); ++i) {
    const double expected = clean.rows[i].measured *
                            (dirty.rows[i].outlier ? so.outlier_factor : 1.0);
    EXPECT_DOUBLE_EQ(dirty.rows[i].measured, expected);
    outliers += dirty.rows[i].outlier;
  }
  const double share =
      static_cast<double>(outliers) / static_cast<double>(clean.rows.size());
  EXPECT_NEAR(share, 0.05, 0.02);
  EXPECT_NE(SimulationToCsv(dirty).find(",outlier\n"), std::string::npos);
  EXPECT_EQ(SimulationToCsv(clean).find("outlier"), std::string::npos);
  so.outlier_fraction = 1.5;
  EXPECT_FALSE(SimulateTof(so).ok());
}

}  // namespace
}  // namespace macrocal::ranging
