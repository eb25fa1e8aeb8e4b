// How a fit ended is a field of its statistics, not text to match.
#include <gtest/gtest.h>

#include <cmath>

#include "macrocal/calibration.h"
#include "testing/test_models.h"

namespace macrocal {
namespace {

PairObservations Rows() {
  PairObservations obs;
  obs.devices.Intern("a");
  obs.devices.Intern("t");
  for (int k = 1; k <= 12; ++k) {
    obs.source.push_back(0);
    obs.target.push_back(1);
    obs.value.push_back(k);
    // scale 2, one outlier
    obs.reference.push_back(2.0 * k + (k == 7 ? 5.0 : 0.01 * std::sin(k)));
    obs.input_row.push_back(k - 1);
  }
  return obs;
}

TEST(Termination, DirectConvergedOrIterationLimit) {
  const testing::ScaleModel model;
  CalibrationOptions o;
  Result<CalibrationResult> direct = Calibrate(model, Rows(), o);
  ASSERT_TRUE(direct.ok()) << direct.status().message();
  EXPECT_EQ(direct->statistics.termination, Termination::kDirect);
  o.loss = Loss::kHuber;
  Result<CalibrationResult> robust = Calibrate(model, Rows(), o);
  ASSERT_TRUE(robust.ok()) << robust.status().message();
  EXPECT_EQ(robust->statistics.termination, Termination::kConverged);
  o.max_irls_iterations = 1;
  Result<CalibrationResult> cut = Calibrate(model, Rows(), o);
  ASSERT_TRUE(cut.ok()) << cut.status().message();
  EXPECT_EQ(cut->statistics.termination, Termination::kIterationLimit);
  EXPECT_STREQ(ToString(Termination::kIterationLimit), "iteration limit");
}

}  // namespace
}  // namespace macrocal
