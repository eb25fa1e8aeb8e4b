// The enum ↔ name tables: both directions, and unknown names refused with
// every allowed name listed.
#include "macrocal/name_table.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "macrocal/calibration.h"
#include "macrocal/parameter_values.h"
#include "macrocal/repeated_observations.h"
#include "macrocal/robust_loss.h"

namespace macrocal {
namespace {

using ::testing::HasSubstr;

enum class Colour { kRed, kGreen, kBlue };
constexpr NameTable<Colour, 3> kColours{
    {{Colour::kRed, "red"}, {Colour::kGreen, "green"}, {Colour::kBlue, "blue"}},
    "colour"};

TEST(NameTable, BothDirectionsAndTheChoices) {
  EXPECT_STREQ(kColours.Name(Colour::kGreen), "green");
  EXPECT_EQ(*kColours.Parse("blue"), Colour::kBlue);
  EXPECT_EQ(kColours.Choices(), "red, green or blue");
  Result<Colour> bad = kColours.Parse("Blue");
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(bad.status().message(),
            "unknown colour 'Blue' (choose red, green or blue)");
}

TEST(NameTable, EveryLibraryEnumReadsBackWhatItWrites) {
  for (Method m : {Method::kNone, Method::kUniform, Method::kIterative,
                   Method::kMean, Method::kJoint, Method::kReference}) {
    EXPECT_EQ(*ParseMethod(ToString(m)), m);
  }
  for (GaugePolicy g : {GaugePolicy::kReference, GaugePolicy::kSumToZero}) {
    EXPECT_EQ(*ParseGaugePolicy(ToString(g)), g);
  }
  for (Loss l : {Loss::kSquared, Loss::kHuber, Loss::kCauchy, Loss::kTukey}) {
    EXPECT_EQ(*ParseLoss(ToString(l)), l);
  }
  for (Aggregation a :
       {Aggregation::kNone, Aggregation::kMean, Aggregation::kMedian}) {
    EXPECT_EQ(*ParseAggregation(ToString(a)), a);
  }
  EXPECT_STREQ(ToString(ParameterStatus::kGaugeFixed), "gauge");
  EXPECT_THAT(ParseLoss("l1").status().message(),
              HasSubstr("choose squared, huber, cauchy or tukey"));
}

}  // namespace
}  // namespace macrocal
