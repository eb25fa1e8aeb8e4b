// Scale gauge directions (GaugeDirection::scale, Model::NormalizeGauge) on a
// toy homogeneous model: every device has a rate ρ (default 1) and a pair
// says ρ_b·value − ρ_a·reference = 0. Multiplying every ρ by λ scales every
// residual, so least squares alone goes to the trivial ρ = 0.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "macrocal/calibration.h"

namespace macrocal {
namespace {

class RateModel : public Model {
 public:
  enum class Gauge { kNone, kPlain, kScale };
  explicit RateModel(Gauge gauge) : gauge_(gauge) {
    specs_ = {{"rate", "1", 1.0, 0, "rate", false}};
  }
  std::string name() const override { return "rate"; }
  std::vector<std::string> roles() const override { return {"a", "b"}; }
  const std::vector<ParameterSpec>& parameters() const override {
    return specs_;
  }
  PairColumns columns() const override { return {}; }
  std::vector<GaugeDirection> declared_gauge() const override {
    if (gauge_ == Gauge::kNone) return {};
    return {{"rate x lambda", {1.0}, gauge_ == Gauge::kScale}};
  }
  Status Linearize(const PairObservations& obs, const ParameterValues&,
                   DesignRows* rows) const override {
    rows->terms = {{1, 0}, {0, 0}};
    rows->coefficients.clear();
    for (int64_t i = 0; i < obs.size(); ++i) {
      rows->coefficients.push_back(obs.value[i]);
      rows->coefficients.push_back(-obs.reference[i]);
    }
    rows->offset.assign(obs.size(), 0.0);
    rows->target.assign(obs.size(), 0.0);
    return Status::Ok();
  }
  std::vector<double> Calibrate(const PairObservations& obs,
                                const ParameterValues&) const override {
    return std::vector<double>(obs.size(), 0.0);
  }
  std::string calibrated_unit() const override { return "1"; }
  // Canonical representative: mean rate 1.
  void NormalizeGauge(const std::vector<int32_t>& devices,
                      ParameterValues* values) const override {
    ++normalize_calls;
    double mean = 0;
    for (int32_t d : devices) mean += values->value(d, 0);
    mean /= static_cast<double>(devices.size());
    for (int32_t d : devices) values->value(d, 0) /= mean;
  }
  mutable int normalize_calls = 0;

 private:
  Gauge gauge_;
  std::vector<ParameterSpec> specs_;
};

// Devices 0..n-1 with true rates; value = x/ρ_b, reference = x/ρ_a (+noise).
PairObservations Data(const std::vector<double>& rate, double noise) {
  PairObservations p;
  const int n = static_cast<int>(rate.size());
  for (int d = 0; d < n; ++d) p.devices.Intern("d" + std::to_string(d));
  std::mt19937_64 rng(5);
  std::normal_distribution<double> normal(0, noise);
  for (int a = 0; a < n; ++a) {
    for (int b = a + 1; b < n; ++b) {
      for (double x : {1.0, 2.0, 3.0}) {
        p.source.push_back(a);
        p.target.push_back(b);
        p.value.push_back(x / rate[b] + normal(rng));
        p.reference.push_back(x / rate[a] + normal(rng));
        p.input_row.push_back(static_cast<int64_t>(p.input_row.size()));
      }
    }
  }
  return p;
}

const std::vector<double> kRates = {1.0, 1.5, 0.5, 2.0};

TEST(ScaleGauge, WithoutItLeastSquaresReturnsTheTrivialZero) {
  const RateModel model(RateModel::Gauge::kNone);
  Result<CalibrationResult> r = Calibrate(model, Data(kRates, 1e-3), {});
  ASSERT_TRUE(r.ok()) << r.status().message();
  for (int d = 0; d < 4; ++d) EXPECT_NEAR(r->values.value(d, 0), 0, 1e-12);
}

TEST(ScaleGauge, AsAPlainDirectionItFailsTheNumericCheck) {
  const RateModel model(RateModel::Gauge::kPlain);
  Result<CalibrationResult> r = Calibrate(model, Data(kRates, 1e-3), {});
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kNumerical);
}

TEST(ScaleGauge, ReferencePolicyPinsTheReferenceDevice) {
  const RateModel model(RateModel::Gauge::kScale);
  CalibrationOptions o;
  o.gauge = GaugePolicy::kReference;
  o.reference = "d1";
  Result<CalibrationResult> r = Calibrate(model, Data(kRates, 1e-3), o);
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_EQ(r->gauge.size(), 1u);
  EXPECT_EQ(r->gauge[0].reference, "d1");
  ASSERT_EQ(r->gauge[0].pinned.size(), 1u);
  EXPECT_EQ(r->gauge[0].pinned[0], "rate[d1] = 1");
  EXPECT_EQ(r->values.status(1, 0), ParameterStatus::kGaugeFixed);
  EXPECT_EQ(r->statistics.gauge_constraints, 1);
  EXPECT_EQ(model.normalize_calls, 0);
  for (int d = 0; d < 4; ++d) {
    EXPECT_NEAR(r->values.value(d, 0), kRates[d] / kRates[1], 1e-2) << d;
  }
}

TEST(ScaleGauge, SumToZeroHandsTheComponentToTheModel) {
  const RateModel model(RateModel::Gauge::kScale);
  // (Standard errors off: their Jacobian calls NormalizeGauge once more per
  // estimated unknown.)
  CalibrationOptions o;
  o.uncertainty = UncertaintyMode::kOff;
  Result<CalibrationResult> r = Calibrate(model, Data(kRates, 1e-3), o);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(model.normalize_calls, 1);
  EXPECT_TRUE(r->gauge[0].pinned.empty());
  double mean = 0;
  for (int d = 0; d < 4; ++d) {
    EXPECT_EQ(r->values.status(d, 0), ParameterStatus::kEstimated);
    mean += r->values.value(d, 0) / 4;
  }
  EXPECT_NEAR(mean, 1, 1e-12);
  const double true_mean = (1.0 + 1.5 + 0.5 + 2.0) / 4;
  for (int d = 0; d < 4; ++d) {
    EXPECT_NEAR(r->values.value(d, 0), kRates[d] / true_mean, 1e-2) << d;
  }
}

}  // namespace
}  // namespace macrocal
