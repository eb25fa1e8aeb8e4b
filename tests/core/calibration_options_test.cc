#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "macrocal/calibration.h"
#include "testing/pair_rows.h"
#include "testing/test_models.h"

namespace macrocal {
namespace {

using ::testing::HasSubstr;

TEST(CalibrationOptionsTest, DefaultsAreValid) {
  EXPECT_TRUE(CalibrationOptions().Validate().ok());
}

TEST(CalibrationOptionsTest, TuningConstantMustBeFiniteAndNotNegative) {
  for (double tuning :
       {std::nan(""), -1.0, std::numeric_limits<double>::infinity()}) {
    CalibrationOptions o;
    o.loss = Loss::kHuber;
    o.loss_tuning = tuning;
    const Status s = o.Validate();
    EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << tuning;
    EXPECT_THAT(s.message(), HasSubstr("tuning constant"));
  }
}

TEST(CalibrationOptionsTest, IterationLimitsAtLeastOne) {
  CalibrationOptions o;
  o.max_irls_iterations = 0;
  EXPECT_EQ(o.Validate().code(), StatusCode::kInvalidArgument);
}

TEST(CalibrationOptionsTest, HeldValuesWithinTheSquarableRange) {
  CalibrationOptions o;
  o.hold = {{"n0", "tx_bias", 1e308}};
  Status s = o.Validate();
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), HasSubstr("hold n0:tx_bias"));
  EXPECT_THAT(s.message(), HasSubstr("1e+308"));
  o.hold = {{"n0", "tx_bias", 1e150}, {"n1", "", std::nan("")}};
  EXPECT_TRUE(o.Validate().ok());
}

TEST(CalibrationOptionsTest, PriorSigmaThatWouldOverflowIsAHold) {
  CalibrationOptions o;
  o.priors = {{"n0", "tx_bias", 0.0, 1e-300}};
  Status s = o.Validate();
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), HasSubstr("overflows"));
  EXPECT_THAT(s.message(), HasSubstr("hold the parameter at 0"));
  o.priors = {{"", "tx_gain", 0.5, 1e200}};
  EXPECT_THAT(o.Validate().message(), HasSubstr("no information"));
  o.priors = {{"", "tx_gain", std::nan(""), 1}};
  EXPECT_THAT(o.Validate().message(), HasSubstr("the mean"));
  o.priors = {{"", "tx_gain", 0.5, 0}};
  EXPECT_THAT(o.Validate().message(), HasSubstr("positive finite"));
  o.priors = {{"", "tx_gain", 0.5, 1e-100}};
  EXPECT_TRUE(o.Validate().ok());
}

TEST(CalibrationOptionsTest, CalibrateValidatesFirst) {
  const testing::ScaleModel model;
  const PairObservations obs = testing::Rows({{"a", "b", 1, 2}});
  CalibrationOptions o;
  o.loss_tuning = std::nan("");
  Result<CalibrationResult> r = Calibrate(model, obs, o);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace macrocal
