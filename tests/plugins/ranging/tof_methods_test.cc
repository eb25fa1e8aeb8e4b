// Method and gauge names, and the uncalibrated default values.
#include "macrocal/calibration.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <set>
#include <string>

#include "ranging/tof_model.h"

namespace macrocal {
namespace {

using ::testing::AllOf;
using ::testing::ElementsAre;
using ::testing::HasSubstr;
using Slot = ranging::TofModel::Slot;

TEST(Method, NamesRoundTrip) {
  const std::vector<Method> all = AllMethods();
  EXPECT_THAT(all,
              ElementsAre(Method::kNone, Method::kUniform, Method::kIterative,
                          Method::kMean, Method::kJoint));
  std::set<std::string> names;
  for (Method m : all) {
    const std::string name = ToString(m);
    names.insert(name);
    Result<Method> parsed = ParseMethod(name);
    ASSERT_TRUE(parsed.ok()) << name << ": " << parsed.status().message();
    EXPECT_EQ(*parsed, m) << name;
  }
  EXPECT_EQ(names.size(), all.size());
  EXPECT_STREQ(ToString(Method::kNone), "none");
  EXPECT_STREQ(ToString(Method::kUniform), "uniform");
  EXPECT_STREQ(ToString(Method::kIterative), "iterative");
  EXPECT_STREQ(ToString(Method::kMean), "mean");
  EXPECT_STREQ(ToString(Method::kJoint), "joint");
}

TEST(Method, UnknownNamesAreErrorsListingTheChoices) {
  for (const char* bad : {"", "Joint", "joint ", "least-squares", "all"}) {
    SCOPED_TRACE(std::string("'") + bad + "'");
    Result<Method> parsed = ParseMethod(bad);
    ASSERT_FALSE(parsed.ok());
    EXPECT_EQ(parsed.status().code(), StatusCode::kInvalidArgument);
    EXPECT_THAT(
        parsed.status().message(),
        AllOf(HasSubstr(std::string("'") + bad + "'"), HasSubstr("none"),
              HasSubstr("uniform"), HasSubstr("iterative"), HasSubstr("mean"),
              HasSubstr("joint")));
  }
}

TEST(GaugePolicy, NamesRoundTrip) {
  for (GaugePolicy g : {GaugePolicy::kReference, GaugePolicy::kSumToZero}) {
    Result<GaugePolicy> parsed = ParseGaugePolicy(ToString(g));
    ASSERT_TRUE(parsed.ok()) << parsed.status().message();
    EXPECT_EQ(*parsed, g);
  }
  EXPECT_STREQ(ToString(GaugePolicy::kReference), "reference");
  EXPECT_STREQ(ToString(GaugePolicy::kSumToZero), "sum-to-zero");
}

TEST(GaugePolicy, UnknownNamesAreErrorsListingTheChoices) {
  for (const char* bad : {"", "sum_to_zero", "Reference", "sum-to-zero "}) {
    SCOPED_TRACE(std::string("'") + bad + "'");
    Result<GaugePolicy> parsed = ParseGaugePolicy(bad);
    ASSERT_FALSE(parsed.ok());
    EXPECT_EQ(parsed.status().code(), StatusCode::kInvalidArgument);
    EXPECT_THAT(parsed.status().message(),
                AllOf(HasSubstr(std::string("'") + bad + "'"),
                      HasSubstr("reference"), HasSubstr("sum-to-zero")));
  }
}

TEST(CalibrationOptions, Defaults) {
  const CalibrationOptions o;
  EXPECT_EQ(o.method, Method::kJoint);
  EXPECT_EQ(o.gauge, GaugePolicy::kSumToZero);
  EXPECT_TRUE(o.reference.empty());
  EXPECT_TRUE(o.reference_receiver.empty());
}

TEST(DefaultValues, EveryParameterAtItsDefaultWithStatusDefault) {
  const ranging::TofModel model(ranging::TofOptions{});
  const ParameterValues v = DefaultValues(model, 3);
  ASSERT_EQ(v.num_devices(), 3);
  ASSERT_EQ(v.num_slots(), 4);
  for (int32_t d = 0; d < 3; ++d) {
    EXPECT_EQ(v.value(d, Slot::kTxBias), 0.0);
    EXPECT_EQ(v.value(d, Slot::kRxBias), 0.0);
    EXPECT_EQ(v.value(d, Slot::kTxGain), 0.5);
    EXPECT_EQ(v.value(d, Slot::kRxGain), 0.5);
    for (int s = 0; s < 4; ++s) {
      EXPECT_EQ(v.status(d, s), ParameterStatus::kDefault);
      EXPECT_TRUE(v.usable(d, s));
    }
  }
}

TEST(DefaultValues, ModelFixedSlotsAreMarkedFixed) {
  ranging::TofOptions options;
  options.fixed_gain = true;
  const ranging::TofModel model(options);
  const ParameterValues v = DefaultValues(model, 2);
  for (int32_t d = 0; d < 2; ++d) {
    EXPECT_EQ(v.status(d, Slot::kTxBias), ParameterStatus::kDefault);
    EXPECT_EQ(v.status(d, Slot::kRxBias), ParameterStatus::kDefault);
    EXPECT_EQ(v.status(d, Slot::kTxGain), ParameterStatus::kFixed);
    EXPECT_EQ(v.status(d, Slot::kRxGain), ParameterStatus::kFixed);
    EXPECT_EQ(v.value(d, Slot::kTxGain), 0.5);
    EXPECT_TRUE(v.usable(d, Slot::kRxGain));
  }
}

TEST(DefaultValues, TiedSlotsKeepStatusDefault) {
  ranging::TofOptions options;
  options.tie_tx_rx = true;
  const ranging::TofModel model(options);
  const ParameterValues v = DefaultValues(model, 1);
  for (int s = 0; s < 4; ++s) {
    EXPECT_EQ(v.status(0, s), ParameterStatus::kDefault);
  }
}

TEST(DefaultValues, NoDevices) {
  const ranging::TofModel model(ranging::TofOptions{});
  const ParameterValues v = DefaultValues(model, 0);
  EXPECT_EQ(v.num_devices(), 0);
  EXPECT_EQ(v.num_slots(), 4);
  EXPECT_TRUE(v.raw().empty());
}

TEST(Calibrate, NoneKeepsTheDefaults) {
  const ranging::TofModel model(ranging::TofOptions{});
  PairObservations obs;
  obs.source = {obs.devices.Intern("a")};
  obs.target = {obs.devices.Intern("b")};
  obs.value = {2.0};
  obs.reference = {1.0};
  obs.input_row = {0};
  CalibrationOptions options;
  options.method = Method::kNone;
  Result<CalibrationResult> r = Calibrate(model, obs, options);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->method, Method::kNone);
  EXPECT_EQ(r->values.raw(), DefaultValues(model, 2).raw());
  for (int32_t d = 0; d < 2; ++d) {
    for (int s = 0; s < 4; ++s) {
      EXPECT_EQ(r->values.status(d, s), ParameterStatus::kDefault);
    }
  }
  EXPECT_EQ(model.Calibrate(obs, r->values), std::vector<double>{2.0});
}

TEST(ParameterStatus, Names) {
  EXPECT_STREQ(ToString(ParameterStatus::kDefault), "default");
  EXPECT_STREQ(ToString(ParameterStatus::kEstimated), "estimated");
  EXPECT_STREQ(ToString(ParameterStatus::kFixed), "fixed");
  EXPECT_STREQ(ToString(ParameterStatus::kGaugeFixed), "gauge");
  EXPECT_STREQ(ToString(ParameterStatus::kHeld), "held");
  EXPECT_STREQ(ToString(ParameterStatus::kUnidentified), "unidentified");
}

}  // namespace
}  // namespace macrocal
