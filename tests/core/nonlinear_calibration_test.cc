// The Gauss–Newton loop of Calibrate for nonlinear models, on a tiny model
// with a closed-form truth:
//
//   prediction = exp(a[s]) + exp(b[t]) · x
//
// (a: role 0, b: role 1, x the reading). With several readings per pair the
// intercept and slope are separate, so there is no gauge; data generated
// from known a, b must be reproduced exactly.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "macrocal/calibration.h"
#include "macrocal/model.h"

namespace macrocal {
namespace {

using ::testing::HasSubstr;

class ExpModel : public Model {
 public:
  ExpModel() {
    specs_ = {{"a", "1", 0.0, 0, "log intercept"},
              {"b", "1", 0.0, 1, "log slope"}};
  }
  std::string name() const override { return "exp-test"; }
  std::vector<std::string> roles() const override { return {"src", "dst"}; }
  const std::vector<ParameterSpec>& parameters() const override {
    return specs_;
  }
  PairColumns columns() const override { return {}; }
  std::vector<GaugeDirection> declared_gauge() const override { return {}; }
  bool nonlinear() const override { return true; }
  Status Linearize(const PairObservations& obs, const ParameterValues& at,
                   DesignRows* rows) const override {
    rows->terms = {{0, 0}, {1, 1}};
    rows->coefficients.resize(static_cast<size_t>(obs.size()) * 2);
    rows->offset.resize(obs.size());
    for (int64_t i = 0; i < obs.size(); ++i) {
      const double a = at.value(obs.source[i], 0);
      const double b = at.value(obs.target[i], 1);
      const double ea = std::exp(a), eb = std::exp(b) * obs.value[i];
      rows->coefficients[2 * i] = ea;
      rows->coefficients[2 * i + 1] = eb;
      rows->offset[i] = ea + eb - ea * a - eb * b;
    }
    rows->target = obs.reference;
    return Status::Ok();
  }
  std::vector<double> Calibrate(const PairObservations& obs,
                                const ParameterValues& v) const override {
    std::vector<double> out(obs.size());
    for (int64_t i = 0; i < obs.size(); ++i) {
      out[i] = std::exp(v.value(obs.source[i], 0)) +
               std::exp(v.value(obs.target[i], 1)) * obs.value[i];
    }
    return out;
  }
  std::string calibrated_unit() const override { return "1"; }

 private:
  std::vector<ParameterSpec> specs_;
};

// Three devices, every ordered pair, readings x = 1, 2, 3.
PairObservations Data(const double (&a)[3], const double (&b)[3]) {
  PairObservations obs;
  for (const char* id : {"d0", "d1", "d2"}) obs.devices.Intern(id);
  for (int32_t s = 0; s < 3; ++s) {
    for (int32_t t = 0; t < 3; ++t) {
      if (s == t) continue;
      for (double x : {1.0, 2.0, 3.0}) {
        obs.source.push_back(s);
        obs.target.push_back(t);
        obs.value.push_back(x);
        obs.reference.push_back(std::exp(a[s]) + std::exp(b[t]) * x);
        obs.input_row.push_back(obs.size());
      }
    }
  }
  return obs;
}

TEST(NonlinearCalibration, GaussNewtonRecoversAClosedFormTruth) {
  const double a[3] = {1.5, -0.7, 2.2};
  const double b[3] = {-1.0, 0.4, 1.1};
  const PairObservations obs = Data(a, b);
  ExpModel model;
  Result<CalibrationResult> r = Calibrate(model, obs, CalibrationOptions{});
  ASSERT_TRUE(r.ok()) << r.status().message();
  for (int32_t d = 0; d < 3; ++d) {
    EXPECT_NEAR(r->values.value(d, 0), a[d], 1e-9);
    EXPECT_NEAR(r->values.value(d, 1), b[d], 1e-9);
  }
  const FitStatistics& st = r->statistics;
  EXPECT_TRUE(st.nonlinear_converged);
  // From a = b = 0 one linear solve cannot reach the truth.
  EXPECT_GT(st.nonlinear_iterations, 2);
  EXPECT_LT(st.nonlinear_iterations, 100);
  EXPECT_LT(st.chi2, 1e-16);
  ASSERT_EQ(r->stages.size(), 1u);
  EXPECT_THAT(r->stages[0], HasSubstr("Gauss-Newton"));
  EXPECT_THAT(r->stages[0], HasSubstr("converged"));
  for (double res : r->residual) EXPECT_NEAR(res, 0, 1e-9);
}

TEST(NonlinearCalibration, StepHalvingKeepsChi2FromGrowing) {
  // Far from the start, a full Gauss–Newton step of exp() overshoots: the
  // linearisation at 0 predicts the truth e^6 with a step of ≈ e^6.
  const double a[3] = {6.0, 5.5, 6.5};
  const double b[3] = {-3.0, -2.0, -4.0};
  const PairObservations obs = Data(a, b);
  ExpModel model;
  Result<CalibrationResult> r = Calibrate(model, obs, CalibrationOptions{});
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_TRUE(r->statistics.nonlinear_converged);
  EXPECT_GT(r->statistics.step_halvings, 0);
  for (int32_t d = 0; d < 3; ++d) {
    EXPECT_NEAR(r->values.value(d, 0), a[d], 1e-8);
    EXPECT_NEAR(r->values.value(d, 1), b[d], 1e-6);
  }
}

TEST(NonlinearCalibration, IterationCapIsReportedAsNotConverged) {
  const double a[3] = {1.5, -0.7, 2.2};
  const double b[3] = {-1.0, 0.4, 1.1};
  const PairObservations obs = Data(a, b);
  ExpModel model;
  CalibrationOptions o;
  o.max_nonlinear_iterations = 2;
  Result<CalibrationResult> r = Calibrate(model, obs, o);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_FALSE(r->statistics.nonlinear_converged);
  EXPECT_EQ(r->statistics.nonlinear_iterations, 2);
  EXPECT_THAT(r->stages[0], HasSubstr("not converged"));
  bool noted = false;
  for (const std::string& n : r->notes) {
    noted |= n.find("did not converge") != std::string::npos;
  }
  EXPECT_TRUE(noted);
  // χ² of the reported iterate is the model's, not the linearisation's.
  double chi2 = 0;
  const std::vector<double> p = model.Calibrate(obs, r->values);
  for (int64_t i = 0; i < obs.size(); ++i) {
    chi2 += (p[i] - obs.reference[i]) * (p[i] - obs.reference[i]);
  }
  EXPECT_NEAR(r->statistics.chi2, chi2, 1e-9 * (1 + chi2));
}

}  // namespace
}  // namespace macrocal
