#include "macrocal/robust_loss.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace macrocal {
namespace {

TEST(RobustLoss, WeightsMatchTheirDefinitions) {
  EXPECT_EQ(RobustWeight(Loss::kSquared, 100.0, 0), 1.0);
  EXPECT_EQ(RobustWeight(Loss::kHuber, 1.0, 1.345), 1.0);
  EXPECT_DOUBLE_EQ(RobustWeight(Loss::kHuber, -2.69, 1.345), 0.5);
  EXPECT_DOUBLE_EQ(RobustWeight(Loss::kCauchy, 2.385, 2.385), 0.5);
  EXPECT_DOUBLE_EQ(RobustWeight(Loss::kTukey, 0.0, 4.685), 1.0);
  const double u = 4.685 / std::sqrt(2.0);  // (1 − ½)² = ¼
  EXPECT_NEAR(RobustWeight(Loss::kTukey, u, 4.685), 0.25, 1e-15);
  EXPECT_EQ(RobustWeight(Loss::kTukey, 4.685, 4.685), 0.0);
  EXPECT_EQ(RobustWeight(Loss::kTukey, -10.0, 4.685), 0.0);
}

TEST(RobustLoss, DefaultTuningGivesNinetyFivePercentEfficiency) {
  EXPECT_EQ(DefaultTuning(Loss::kHuber), 1.345);
  EXPECT_EQ(DefaultTuning(Loss::kCauchy), 2.385);
  EXPECT_EQ(DefaultTuning(Loss::kTukey), 4.685);
  EXPECT_EQ(DefaultTuning(Loss::kSquared), 0.0);
}

TEST(RobustLoss, ScaleIsMadOverPointSixSevenFourFive) {
  // Median 3; absolute deviations {2, 1, 0, 1, 97} -> median 1.
  EXPECT_DOUBLE_EQ(RobustScale({1, 2, 3, 4, 100}), 1.0 / 0.6745);
  // Non-finite values are ignored; even counts use the middle mean.
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_DOUBLE_EQ(RobustScale({nan, -1, 1}), 1.0 / 0.6745);
  EXPECT_EQ(RobustScale({}), 0.0);
}

TEST(RobustLoss, NamesRoundTrip) {
  for (Loss l : {Loss::kSquared, Loss::kHuber, Loss::kCauchy, Loss::kTukey}) {
    Result<Loss> parsed = ParseLoss(ToString(l));
    ASSERT_TRUE(parsed.ok());
    EXPECT_EQ(*parsed, l);
  }
  EXPECT_FALSE(ParseLoss("bisquare").ok());
}

}  // namespace
}  // namespace macrocal
