// ParameterConstraints::shared_slots: a slot with one value for all devices.
//
// A toy linear model, value = a[t] + b[r] + k · x with x the reference column
// and k shared by the whole network. Known answers come from noise-free data:
// joint must recover k and every a[t] + b[r] exactly; the declared gauge
// (a + c, b − c) is fixed per connected component, also when k links two
// components that no observation joins; a declaration that moves the shared
// slot is caught by the numerical gauge check.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "macrocal/calibration.h"
#include "macrocal/model.h"

namespace macrocal {
namespace {

using ::testing::HasSubstr;

class SharedSlopeModel : public Model {
 public:
  explicit SharedSlopeModel(bool shared, bool bad_gauge = false)
      : shared_(shared), bad_gauge_(bad_gauge) {
    specs_ = {{"a", "1", 0.0, 0, "source offset"},
              {"b", "1", 0.0, 1, "target offset"},
              {"k", "1", 1.0, 1, "slope", true}};
  }
  std::string name() const override { return "shared-slope"; }
  std::vector<std::string> roles() const override { return {"src", "dst"}; }
  const std::vector<ParameterSpec>& parameters() const override {
    return specs_;
  }
  PairColumns columns() const override { return {}; }
  std::vector<GaugeDirection> declared_gauge() const override {
    std::vector<GaugeDirection> g = {{"a + c, b - c", {1, -1, 0}}};
    if (bad_gauge_) g.push_back({"k + c", {0, 0, 1}});
    return g;
  }
  ParameterConstraints constraints() const override {
    ParameterConstraints c;
    if (shared_) c.shared_slots = {2};
    return c;
  }
  Status Linearize(const PairObservations& obs, const ParameterValues&,
                   DesignRows* rows) const override {
    rows->terms = {{0, 0}, {1, 1}, {1, 2}};
    rows->coefficients.clear();
    for (int64_t i = 0; i < obs.size(); ++i) {
      rows->coefficients.insert(rows->coefficients.end(),
                                {1.0, 1.0, obs.reference[i]});
    }
    rows->offset.assign(obs.size(), 0.0);
    rows->target = obs.value;
    return Status::Ok();
  }
  std::vector<double> Calibrate(const PairObservations& obs,
                                const ParameterValues&) const override {
    return obs.value;
  }
  std::string calibrated_unit() const override { return "1"; }

 private:
  bool shared_, bad_gauge_;
  std::vector<ParameterSpec> specs_;
};

// Two groups of `n` devices each, every ordered pair within a group, none
// across; true a = 0.3 d, b = −0.2 d + 1, k = 2.5.
PairObservations TwoGroups(int n, bool join) {
  PairObservations obs;
  for (int d = 0; d < 2 * n; ++d) obs.devices.Intern("d" + std::to_string(d));
  auto add = [&](int t, int r) {
    // Not a sum f(t) + g(r): otherwise k would be confounded with a and b.
    const double x = 1.0 + 0.25 * t * r + 0.1 * ((7 * t + 3 * r) % 5);
    obs.source.push_back(t);
    obs.target.push_back(r);
    obs.reference.push_back(x);
    obs.value.push_back(0.3 * t + (-0.2 * r + 1.0) + 2.5 * x);
    obs.input_row.push_back(obs.size() - 1);
  };
  for (int g = 0; g < 2; ++g) {
    for (int t = g * n; t < (g + 1) * n; ++t) {
      for (int r = g * n; r < (g + 1) * n; ++r) {
        if (t != r) add(t, r);
      }
    }
  }
  if (join) add(0, n);
  return obs;
}

TEST(SharedSlots, JointRecoversTheSharedSlopeAndFixesAGaugePerComponent) {
  const SharedSlopeModel model(/*shared=*/true);
  const PairObservations obs = TwoGroups(4, /*join=*/false);
  Result<CalibrationResult> fit = Calibrate(model, obs, {});
  ASSERT_TRUE(fit.ok()) << fit.status().message();
  // The shared slope does not merge the two groups: each keeps its gauge.
  ASSERT_EQ(fit->gauge.size(), 2u);
  for (const ComponentGauge& g : fit->gauge) {
    EXPECT_EQ(g.num_devices, 4);
    EXPECT_THAT(g.directions, ::testing::ElementsAre("a + c, b - c"));
  }
  // Unknowns: 8 a + 8 b + 1 k, minus 2 gauge constraints.
  EXPECT_EQ(fit->statistics.unknowns, 15);
  for (int d = 0; d < 8; ++d) {
    EXPECT_NEAR(fit->values.value(d, 2), 2.5, 1e-9);
    EXPECT_EQ(fit->values.status(d, 2), ParameterStatus::kEstimated);
  }
  for (int64_t i = 0; i < obs.size(); ++i) {
    const int32_t t = obs.source[i], r = obs.target[i];
    EXPECT_NEAR(fit->values.value(t, 0) + fit->values.value(r, 1),
                0.3 * t - 0.2 * r + 1.0, 1e-9);
  }
  EXPECT_LT(fit->statistics.rms_residual, 1e-9);
}

TEST(SharedSlots, WithoutSharingEachDeviceHasItsOwnSlope) {
  const SharedSlopeModel model(/*shared=*/false);
  const PairObservations obs = TwoGroups(4, /*join=*/true);
  Result<CalibrationResult> fit = Calibrate(model, obs, {});
  ASSERT_TRUE(fit.ok()) << fit.status().message();
  EXPECT_EQ(fit->statistics.unknowns, 8 * 3 - 1);
  for (int d = 0; d < 8; ++d) EXPECT_NEAR(fit->values.value(d, 2), 2.5, 1e-8);
}

TEST(SharedSlots, AGaugeDeclarationThatMovesTheSharedSlotIsCaught) {
  const SharedSlopeModel model(/*shared=*/true, /*bad_gauge=*/true);
  const PairObservations obs = TwoGroups(4, /*join=*/true);
  Result<CalibrationResult> fit = Calibrate(model, obs, {});
  ASSERT_FALSE(fit.ok());
  EXPECT_EQ(fit.status().code(), StatusCode::kNumerical);
  EXPECT_THAT(fit.status().message(),
              HasSubstr("declares a gauge direction that changes"));
}

TEST(SharedSlots, RoleWiseMethodsFixOrFreeTheSharedSlotAsItsRole) {
  const SharedSlopeModel model(/*shared=*/true);
  const PairObservations obs = TwoGroups(4, /*join=*/true);
  for (Method m : {Method::kUniform, Method::kMean}) {
    CalibrationOptions o;
    o.method = m;
    Result<CalibrationResult> fit = Calibrate(model, obs, o);
    ASSERT_TRUE(fit.ok()) << ToString(m) << ": " << fit.status().message();
    // One value for all devices; mean frees the dst role, so k is fitted.
    for (int d = 0; d < 8; ++d) {
      EXPECT_EQ(fit->values.value(d, 2), fit->values.value(0, 2))
          << ToString(m);
      EXPECT_EQ(fit->values.status(d, 2), ParameterStatus::kEstimated);
    }
  }
  // Iterative stage 1: each dst device sees the reference src once, so the
  // shared k and the b of every dst are not separable (each device block and
  // the shared block alone are fine; their Schur complement is singular): k
  // is held at its default with a note, and every b takes the correction.
  CalibrationOptions o;
  o.method = Method::kIterative;
  Result<CalibrationResult> fit = Calibrate(model, obs, o);
  ASSERT_TRUE(fit.ok()) << fit.status().message();
  for (int d = 0; d < 8; ++d) {
    EXPECT_EQ(fit->values.value(d, 2), 1.0);
    EXPECT_EQ(fit->values.status(d, 2), ParameterStatus::kHeld);
  }
  bool noted = false;
  for (const std::string& note : fit->notes) {
    noted |= note.find(
                 "cannot separate k[all devices] from the parameters "
                 "of the individual devices") != std::string::npos;
  }
  EXPECT_TRUE(noted) << ::testing::PrintToString(fit->notes);
  // Stage 1 is then exact for the receivers of the reference (device 0,
  // which has the most src rows): b[r] = value − a[0] − k·x of that row.
  for (int64_t i = 0; i < obs.size(); ++i) {
    if (obs.source[i] != 0) continue;
    EXPECT_NEAR(fit->values.value(obs.target[i], 1),
                obs.value[i] - 0.0 - 1.0 * obs.reference[i], 1e-9);
  }
}

}  // namespace
}  // namespace macrocal
