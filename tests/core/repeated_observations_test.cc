// Aggregation of repeated measurements: grouping, mean, median, spread.
#include "macrocal/repeated_observations.h"

#include <gtest/gtest.h>

#include <cmath>

namespace macrocal {
namespace {

PairObservations Sample(bool weighted) {
  PairObservations obs;
  const int32_t a = obs.devices.Intern("a"), b = obs.devices.Intern("b");
  // a→b at 10 m: 1, 2, 3, 10; b→a at 10 m: 5; a→b at 20 m: 7, 9.
  const double values[] = {1, 2, 5, 3, 7, 10, 9};
  const int32_t src[] = {a, a, b, a, a, a, a};
  const int32_t dst[] = {b, b, a, b, b, b, b};
  const double ref[] = {10, 10, 10, 10, 20, 10, 20};
  for (int i = 0; i < 7; ++i) {
    obs.source.push_back(src[i]);
    obs.target.push_back(dst[i]);
    obs.value.push_back(values[i]);
    obs.reference.push_back(ref[i]);
    obs.input_row.push_back(i);
    if (weighted) obs.weight.push_back(i + 1.0);
  }
  return obs;
}

TEST(RepeatedObservations, MeanPerDirectedPairAndKnownAnswer) {
  const AggregatedObservations g =
      AggregateRepeatedObservations(Sample(false), Aggregation::kMean);
  ASSERT_EQ(g.observations.size(), 3);
  EXPECT_DOUBLE_EQ(g.observations.value[0], 4.0);  // (1+2+3+10)/4
  EXPECT_DOUBLE_EQ(g.observations.value[1], 5.0);
  EXPECT_DOUBLE_EQ(g.observations.value[2], 8.0);
  EXPECT_EQ(g.count[0], 4);
  EXPECT_EQ(g.count[1], 1);
  EXPECT_EQ(g.observations.input_row[2], 4);
  EXPECT_NEAR(g.within_sd[0], std::sqrt((9 + 4 + 1 + 36) / 3.0), 1e-12);
  EXPECT_EQ(g.within_sd[1], 0.0);
  EXPECT_TRUE(g.observations.weight.empty());
}

TEST(RepeatedObservations, MedianResistsTheOutlier) {
  const AggregatedObservations g =
      AggregateRepeatedObservations(Sample(false), Aggregation::kMedian);
  EXPECT_DOUBLE_EQ(g.observations.value[0], 2.5);  // median of 1,2,3,10
  EXPECT_DOUBLE_EQ(g.observations.value[2], 8.0);
}

TEST(RepeatedObservations, WeightsBecomeTheGroupMean) {
  const AggregatedObservations g =
      AggregateRepeatedObservations(Sample(true), Aggregation::kMean);
  ASSERT_EQ(g.observations.weight.size(), 3u);
  EXPECT_DOUBLE_EQ(g.observations.weight[0], (1 + 2 + 4 + 6) / 4.0);
}

TEST(RepeatedObservations, NoneKeepsEveryRow) {
  const AggregatedObservations g =
      AggregateRepeatedObservations(Sample(false), Aggregation::kNone);
  EXPECT_EQ(g.observations.size(), 7);
}

TEST(RepeatedObservations, Names) {
  EXPECT_EQ(*ParseAggregation("median"), Aggregation::kMedian);
  EXPECT_FALSE(ParseAggregation("avg").ok());
}

}  // namespace
}  // namespace macrocal
