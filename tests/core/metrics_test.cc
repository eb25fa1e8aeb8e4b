// SummarizeErrors against hand-computed answers, with uncalibrated (NaN)
// entries counted in the coverage.
#include "macrocal/metrics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

namespace macrocal {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

TEST(SummarizeErrors, HandComputedWithAMissingValue) {
  // Errors 1, (missing), 2, 0, 1 against truths 10, 5, 20, 40, 25.
  const std::vector<double> calibrated = {11, kNaN, 18, 40, 24};
  const std::vector<double> truth = {10, 5, 20, 40, 25};
  const ErrorSummary s = SummarizeErrors(calibrated, truth);
  EXPECT_EQ(s.total, 5);
  EXPECT_EQ(s.evaluated, 4);
  EXPECT_DOUBLE_EQ(s.coverage(), 0.8);
  // (0.1 + 0.1 + 0 + 0.04) / 4
  EXPECT_DOUBLE_EQ(s.avg_rel_error, 0.06);
  EXPECT_DOUBLE_EQ(s.rmse, std::sqrt((1.0 + 4.0 + 0.0 + 1.0) / 4.0));
  EXPECT_DOUBLE_EQ(s.max_abs_error, 2.0);
  EXPECT_DOUBLE_EQ(s.median_abs_error, 1.0);  // of {0, 1, 1, 2}
}

TEST(SummarizeErrors, OddCountMedianAndSignsOfErrors) {
  // Errors −3, +1, −2 (absolute 3, 1, 2).
  const std::vector<double> calibrated = {97, 51, 8};
  const std::vector<double> truth = {100, 50, 10};
  const ErrorSummary s = SummarizeErrors(calibrated, truth);
  EXPECT_EQ(s.total, 3);
  EXPECT_EQ(s.evaluated, 3);
  EXPECT_DOUBLE_EQ(s.coverage(), 1.0);
  EXPECT_DOUBLE_EQ(s.avg_rel_error, (0.03 + 0.02 + 0.2) / 3.0);
  EXPECT_DOUBLE_EQ(s.rmse, std::sqrt((9.0 + 1.0 + 4.0) / 3.0));
  EXPECT_DOUBLE_EQ(s.max_abs_error, 3.0);
  EXPECT_DOUBLE_EQ(s.median_abs_error, 2.0);
}

TEST(SummarizeErrors, MissingValuesDoNotShiftTheMedian) {
  // Evaluated errors 5, 1, 3 (median 3) with NaNs interleaved.
  const std::vector<double> calibrated = {kNaN, 15, kNaN, 11, 13, kNaN};
  const std::vector<double> truth = {10, 10, 10, 10, 10, 10};
  const ErrorSummary s = SummarizeErrors(calibrated, truth);
  EXPECT_EQ(s.total, 6);
  EXPECT_EQ(s.evaluated, 3);
  EXPECT_DOUBLE_EQ(s.coverage(), 0.5);
  EXPECT_DOUBLE_EQ(s.median_abs_error, 3.0);
  EXPECT_DOUBLE_EQ(s.max_abs_error, 5.0);
  EXPECT_DOUBLE_EQ(s.avg_rel_error, 0.9 / 3.0);
}

TEST(SummarizeErrors, InfinityCountsAsNotCalibrated) {
  const std::vector<double> calibrated = {
      std::numeric_limits<double>::infinity(), 2.5};
  const std::vector<double> truth = {1, 2};
  const ErrorSummary s = SummarizeErrors(calibrated, truth);
  EXPECT_EQ(s.total, 2);
  EXPECT_EQ(s.evaluated, 1);
  EXPECT_DOUBLE_EQ(s.max_abs_error, 0.5);
  EXPECT_DOUBLE_EQ(s.rmse, 0.5);
  EXPECT_DOUBLE_EQ(s.avg_rel_error, 0.25);
}

TEST(SummarizeErrors, NothingCalibrated) {
  const ErrorSummary s = SummarizeErrors({kNaN, kNaN}, {1, 2});
  EXPECT_EQ(s.total, 2);
  EXPECT_EQ(s.evaluated, 0);
  EXPECT_EQ(s.coverage(), 0.0);
  EXPECT_EQ(s.avg_rel_error, 0.0);
  EXPECT_EQ(s.rmse, 0.0);
  EXPECT_EQ(s.max_abs_error, 0.0);
  EXPECT_EQ(s.median_abs_error, 0.0);
  EXPECT_FALSE(std::isnan(s.rmse));
}

TEST(SummarizeErrors, Empty) {
  const ErrorSummary s = SummarizeErrors({}, {});
  EXPECT_EQ(s.total, 0);
  EXPECT_EQ(s.evaluated, 0);
  EXPECT_EQ(s.coverage(), 0.0);
  EXPECT_EQ(s.rmse, 0.0);
}

TEST(SummarizeErrors, PerfectCalibration) {
  const ErrorSummary s = SummarizeErrors({1, 2, 3}, {1, 2, 3});
  EXPECT_EQ(s.evaluated, 3);
  EXPECT_EQ(s.avg_rel_error, 0.0);
  EXPECT_EQ(s.rmse, 0.0);
  EXPECT_EQ(s.max_abs_error, 0.0);
  EXPECT_EQ(s.median_abs_error, 0.0);
}

TEST(SummarizeErrors, EvenCountMedianIsTheMeanOfTheMiddleTwo) {
  const ErrorSummary s = SummarizeErrors({11, 12, 13, 20}, {10, 10, 10, 10});
  EXPECT_EQ(s.evaluated, 4);
  EXPECT_DOUBLE_EQ(s.median_abs_error, 2.5);
  const ErrorSummary two = SummarizeErrors({1, 4}, {0.5, 1});
  EXPECT_DOUBLE_EQ(two.median_abs_error, (0.5 + 3.0) / 2.0);
}

}  // namespace
}  // namespace macrocal
