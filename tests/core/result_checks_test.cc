// The checks every finished fit goes through (core/src/result_checks.cc):
// non-finite results fail the fit, implausible ones get a note.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <limits>

#include "macrocal/calibration.h"
#include "testing/pair_rows.h"
#include "testing/test_models.h"

namespace macrocal {
namespace {

using ::testing::Contains;
using ::testing::HasSubstr;
using ::testing::Not;

TEST(ResultChecksTest, NonFiniteResultsFailTheFit) {
  // A known answer no reader would accept (they refuse beyond ±1e150),
  // handed to the library directly.
  const testing::ScaleModel model;
  const PairObservations obs = testing::Rows(
      {{"a", "b", 1, 1}, {"a", "c", 2, std::numeric_limits<double>::max()}});
  Result<CalibrationResult> r = Calibrate(model, obs, CalibrationOptions());
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kNumerical);
  EXPECT_THAT(r.status().message(), HasSubstr("not finite"));
}

TEST(ResultChecksTest, FitWorseThanTheMeanGetsANote) {
  // No intercept: scale·v cannot follow answers that do not grow with v.
  const testing::ScaleModel model;
  const PairObservations obs = testing::Rows({{"a", "b", 1, 10},
                                              {"a", "c", 2, 11},
                                              {"a", "d", 3, 9},
                                              {"a", "e", 100, 10}});
  Result<CalibrationResult> r = Calibrate(model, obs, CalibrationOptions());
  ASSERT_TRUE(r.ok()) << r.status().message();
  bool noted = false;
  for (const std::string& note : r->notes) {
    noted |= note.find("worse than their mean") != std::string::npos;
  }
  EXPECT_TRUE(noted);
}

TEST(ResultChecksTest, GoodFitGetsNoNote) {
  const testing::ScaleModel model;
  const PairObservations obs = testing::Rows(
      {{"a", "b", 1, 2.01}, {"a", "c", 2, 3.98}, {"a", "d", 3, 6.02}});
  Result<CalibrationResult> r = Calibrate(model, obs, CalibrationOptions());
  ASSERT_TRUE(r.ok()) << r.status().message();
  for (const std::string& note : r->notes) {
    EXPECT_THAT(note, Not(HasSubstr("implausible")));
  }
}

}  // namespace
}  // namespace macrocal
