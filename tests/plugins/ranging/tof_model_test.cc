// The TOF model through the generic calibration machinery: exact recovery on
// noise-free data, gauge handling, identifiability reports, and agreement
// with an independent dense least-squares solve.
#include "ranging/tof_model.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <random>

#include "macrocal/calibration.h"
#include "ranging/tof_simulator.h"
#include "testing/pair_rows.h"

namespace macrocal::ranging {
namespace {

using Slot = TofModel::Slot;

PairObservations Simulate(SimulationOptions o) {
  Result<Simulation> sim = SimulateTof(o);
  EXPECT_TRUE(sim.ok()) << sim.status().message();
  return SimulationToObservations(*sim);
}

Simulation SimulateRaw(SimulationOptions o) {
  Result<Simulation> sim = SimulateTof(o);
  EXPECT_TRUE(sim.ok());
  return std::move(sim).value();
}

CalibrationResult Fit(const Model& model, const PairObservations& obs,
                      Method method,
                      GaugePolicy gauge = GaugePolicy::kSumToZero) {
  CalibrationOptions o;
  o.method = method;
  o.gauge = gauge;
  Result<CalibrationResult> r = Calibrate(model, obs, o);
  EXPECT_TRUE(r.ok()) << r.status().message();
  return std::move(r).value();
}

TEST(TofModel, NoiseFreeJointReproducesEveryObservationAndTheTruthUpToGauge) {
  SimulationOptions so;
  so.noise_free = true;
  const Simulation sim = SimulateRaw(so);
  const PairObservations obs = SimulationToObservations(sim);
  TofModel model({"cm"});
  for (GaugePolicy gauge : {GaugePolicy::kReference, GaugePolicy::kSumToZero}) {
    const CalibrationResult r = Fit(model, obs, Method::kJoint, gauge);
    const std::vector<double> calibrated = model.Calibrate(obs, r.values);
    for (int64_t i = 0; i < obs.size(); ++i) {
      EXPECT_NEAR(calibrated[i], obs.reference[i], 1e-9 * obs.reference[i]);
    }
    // Parameters equal the truth up to the declared gauge: one common shift
    // c_B of every tx_bias (−c_B of every rx_bias), and likewise c_G.
    const double cb = r.values.value(0, Slot::kTxBias) - sim.devices[0].tx_bias;
    const double cg = r.values.value(0, Slot::kTxGain) - sim.devices[0].tx_gain;
    for (int32_t d = 0; d < obs.devices.size(); ++d) {
      const SimulatedDevice& t = sim.devices[d];
      EXPECT_NEAR(r.values.value(d, Slot::kTxBias) - t.tx_bias, cb, 1e-8);
      EXPECT_NEAR(r.values.value(d, Slot::kRxBias) - t.rx_bias, -cb, 1e-8);
      EXPECT_NEAR(r.values.value(d, Slot::kTxGain) - t.tx_gain, cg, 1e-10);
      EXPECT_NEAR(r.values.value(d, Slot::kRxGain) - t.rx_gain, -cg, 1e-10);
    }
    ASSERT_EQ(r.gauge.size(), 1u);
    EXPECT_EQ(r.gauge[0].directions.size(), 2u);
    EXPECT_EQ(r.statistics.unknowns, 4 * 32 - 2);
  }
}

TEST(TofModel, ShiftingAlongTheDeclaredGaugeChangesNoPrediction) {
  SimulationOptions so;
  so.seed = 7;
  const PairObservations obs = Simulate(so);
  TofModel model({"cm"});
  CalibrationResult r = Fit(model, obs, Method::kJoint);
  const std::vector<double> before = model.Calibrate(obs, r.values);
  for (const GaugeDirection& g : model.declared_gauge()) {
    ParameterValues shifted = r.values;
    for (int32_t d = 0; d < obs.devices.size(); ++d) {
      for (int s = 0; s < 4; ++s)
        shifted.value(d, s) += 3.7 * g.coefficients[s];
    }
    const std::vector<double> after = model.Calibrate(obs, shifted);
    for (int64_t i = 0; i < obs.size(); ++i) {
      EXPECT_NEAR(after[i], before[i], 1e-9 * std::abs(before[i]));
    }
  }
}

TEST(TofModel, ReferenceGaugePinsTheReferenceDeviceAtItsDefaults) {
  const PairObservations obs = Simulate({});
  TofModel model({"cm"});
  CalibrationOptions o;
  o.gauge = GaugePolicy::kReference;
  o.reference = "n5";
  Result<CalibrationResult> r = Calibrate(model, obs, o);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->gauge[0].reference, "n5");
  EXPECT_EQ(r->values.value(5, Slot::kTxBias), 0.0);
  EXPECT_EQ(r->values.value(5, Slot::kTxGain), 0.5);
  EXPECT_EQ(r->values.status(5, Slot::kTxBias), ParameterStatus::kGaugeFixed);
  // Same predictions as the sum-to-zero gauge.
  const CalibrationResult c = Fit(model, obs, Method::kJoint);
  const auto a = model.Calibrate(obs, r->values);
  const auto b = model.Calibrate(obs, c.values);
  for (size_t i = 0; i < a.size(); ++i) EXPECT_NEAR(a[i], b[i], 1e-9 * a[i]);
}

TEST(TofModel, SumToZeroGaugeBalancesTransmittersAndReceivers) {
  const PairObservations obs = Simulate({});
  TofModel model({"cm"});
  const CalibrationResult r = Fit(model, obs, Method::kJoint);
  double bias = 0, gain = 0;
  for (int32_t d = 0; d < obs.devices.size(); ++d) {
    bias += r.values.value(d, Slot::kTxBias) - r.values.value(d, Slot::kRxBias);
    gain += r.values.value(d, Slot::kTxGain) - r.values.value(d, Slot::kRxGain);
  }
  EXPECT_NEAR(bias, 0.0, 1e-9);
  EXPECT_NEAR(gain, 0.0, 1e-12);
}

// Independent check: the full 4n-column least-squares problem solved densely
// (complete orthogonal decomposition, minimum norm) gives the same
// predictions and the same gauge-invariant sums.
TEST(TofModel, JointAgreesWithDenseLeastSquares) {
  for (uint64_t seed = 1; seed <= 4; ++seed) {
    SimulationOptions so;
    so.layout = Layout::kGrid;
    so.grid_x = 3 + static_cast<int>(seed);
    so.grid_y = 3;
    so.seed = seed;
    so.repeats = 2;
    const PairObservations obs = Simulate(so);
    const int n = obs.devices.size();
    Eigen::MatrixXd a = Eigen::MatrixXd::Zero(obs.size(), 4 * n);
    Eigen::VectorXd b(obs.size());
    for (int64_t i = 0; i < obs.size(); ++i) {
      a(i, obs.source[i]) = 1;
      a(i, n + obs.target[i]) = 1;
      a(i, 2 * n + obs.source[i]) = obs.value[i];
      a(i, 3 * n + obs.target[i]) = obs.value[i];
      b(i) = obs.reference[i];
    }
    const Eigen::VectorXd x = a.completeOrthogonalDecomposition().solve(b);
    EXPECT_EQ(a.completeOrthogonalDecomposition().rank(), 4 * n - 2);
    const Eigen::VectorXd dense = a * x;
    TofModel model({"cm"});
    const CalibrationResult r = Fit(model, obs, Method::kJoint);
    const std::vector<double> ours = model.Calibrate(obs, r.values);
    for (int64_t i = 0; i < obs.size(); ++i) {
      EXPECT_NEAR(ours[i], dense(i), 1e-9 * std::abs(dense(i)));
    }
    for (int t = 0; t < n; ++t) {
      for (int q = 0; q < n; ++q) {
        EXPECT_NEAR(
            r.values.value(t, Slot::kTxBias) + r.values.value(q, Slot::kRxBias),
            x(t) + x(n + q), 1e-7);
        EXPECT_NEAR(
            r.values.value(t, Slot::kTxGain) + r.values.value(q, Slot::kRxGain),
            x(2 * n + t) + x(3 * n + q), 1e-10);
      }
    }
  }
}

using macrocal::testing::Rows;

TEST(TofModel, DeviceThatOnlyTransmitsHasUnidentifiedReceiveParameters) {
  PairObservations obs = Simulate({});
  // "x" transmits to three devices and never receives.
  const int32_t x = obs.devices.Intern("x");
  for (int32_t r : {0, 1, 2}) {
    obs.source.push_back(x);
    obs.target.push_back(r);
    obs.value.push_back(100.0 + r);
    obs.reference.push_back(60.0 + r);
    obs.input_row.push_back(obs.size());
  }
  TofModel model({"cm"});
  const CalibrationResult r = Fit(model, obs, Method::kJoint);
  EXPECT_EQ(r.values.status(x, Slot::kRxBias), ParameterStatus::kUnidentified);
  EXPECT_EQ(r.values.status(x, Slot::kRxGain), ParameterStatus::kUnidentified);
  EXPECT_EQ(r.values.status(x, Slot::kTxBias), ParameterStatus::kEstimated);
}

TEST(TofModel, ReceiverHearingOneDistanceHasItsBiasHeldAndANote) {
  PairObservations obs = Simulate({});
  const int32_t y = obs.devices.Intern("y");
  obs.source.push_back(0);
  obs.target.push_back(y);
  obs.value.push_back(150.0);
  obs.reference.push_back(80.0);
  obs.input_row.push_back(obs.size());
  TofModel model({"cm"});
  const CalibrationResult r = Fit(model, obs, Method::kJoint);
  EXPECT_EQ(r.values.status(y, Slot::kRxBias), ParameterStatus::kHeld);
  EXPECT_EQ(r.values.value(y, Slot::kRxBias), 0.0);
  EXPECT_EQ(r.values.status(y, Slot::kRxGain), ParameterStatus::kEstimated);
  std::string held_note;
  for (const std::string& note : r.notes) {
    if (note.find("cannot separate") != std::string::npos) held_note = note;
  }
  EXPECT_NE(held_note.find("rx_bias[y]"), std::string::npos) << held_note;
  EXPECT_NE(held_note.find("rx_gain[y]"), std::string::npos) << held_note;
  // The single observation of y is reproduced exactly: it only fixes the
  // combination rx_bias + 150·rx_gain.
  const auto calibrated = model.Calibrate(obs, r.values);
  EXPECT_NEAR(calibrated.back(), 80.0, 1e-9);
}

TEST(TofModel, SeparateNetworksGetAGaugeEach) {
  SimulationOptions so;
  so.noise_free = true;
  const Simulation a = SimulateRaw(so);
  so.seed = 2;
  const Simulation b = SimulateRaw(so);
  PairObservations obs = SimulationToObservations(a);
  for (const SimulatedRow& row : b.rows) {
    obs.source.push_back(
        obs.devices.Intern("b" + b.devices[row.transmitter].id));
    obs.target.push_back(obs.devices.Intern("b" + b.devices[row.receiver].id));
    obs.value.push_back(row.measured);
    obs.reference.push_back(row.truth);
    obs.input_row.push_back(obs.size());
  }
  TofModel model({"cm"});
  const CalibrationResult r =
      Fit(model, obs, Method::kJoint, GaugePolicy::kReference);
  ASSERT_EQ(r.gauge.size(), 2u);
  EXPECT_EQ(r.gauge[0].pinned.size(), 2u);
  EXPECT_EQ(r.gauge[1].pinned.size(), 2u);
  EXPECT_EQ(r.statistics.unknowns, 4 * 64 - 4);
  const auto calibrated = model.Calibrate(obs, r.values);
  for (int64_t i = 0; i < obs.size(); ++i) {
    EXPECT_NEAR(calibrated[i], obs.reference[i], 1e-9 * obs.reference[i]);
  }
}

TEST(TofModel, TiedBiasesWithFixedGainsRecoverOneDelayPerDevice) {
  // d* − d = δ_t + δ_r on a triangle plus one more node: odd cycles make
  // every δ identifiable, no gauge remains.
  const std::vector<double> delta = {-3.0, -1.5, -2.25, -0.5};
  const double pos[4][2] = {{0, 0}, {4, 0}, {1, 3}, {5, 4}};
  std::vector<std::tuple<std::string, std::string, double, double>> rows;
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 4; ++j) {
      if (i == j) continue;
      const double truth =
          std::hypot(pos[i][0] - pos[j][0], pos[i][1] - pos[j][1]);
      rows.emplace_back("d" + std::to_string(i), "d" + std::to_string(j),
                        truth - delta[i] - delta[j], truth);
    }
  }
  const PairObservations obs = Rows(rows);
  TofModel model({"m", /*tie_tx_rx=*/true, /*fixed_gain=*/true});
  const CalibrationResult r = Fit(model, obs, Method::kJoint);
  ASSERT_EQ(r.gauge.size(), 1u);
  EXPECT_TRUE(r.gauge[0].directions.empty()) << "odd cycles leave no gauge";
  EXPECT_EQ(r.gauge[0].rank, 4);
  EXPECT_EQ(r.gauge[0].unknowns, 4);
  EXPECT_EQ(r.statistics.unknowns, 4);
  for (int d = 0; d < 4; ++d) {
    EXPECT_NEAR(r.values.value(d, Slot::kTxBias), delta[d], 1e-12);
    EXPECT_EQ(r.values.value(d, Slot::kRxBias),
              r.values.value(d, Slot::kTxBias));
    EXPECT_EQ(r.values.status(d, Slot::kTxGain), ParameterStatus::kFixed);
  }
}

TEST(TofModel, TiedBiasesOnABipartiteNetworkAreAnErrorWhenStrict) {
  // Pairs only between {a, b} and {c, d}: δ_a,b + c and δ_c,d − c are
  // invisible. Not a declared gauge: a strict solve must say so, naming
  // devices (without strict: weak_corners_test.cc).
  std::vector<std::tuple<std::string, std::string, double, double>> rows;
  for (std::string x : {"a", "b"}) {
    for (std::string y : {"c", "d"}) {
      rows.emplace_back(x, y, 12.0, 10.0);
      rows.emplace_back(y, x, 12.5, 10.0);
    }
  }
  TofModel model({"m", true, true});
  CalibrationOptions o;
  o.strict = true;
  Result<CalibrationResult> r = Calibrate(model, Rows(rows), o);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kUnidentifiable);
  EXPECT_FALSE(r.status().devices().empty());
  EXPECT_NE(r.status().message().find("bias"), std::string::npos);
}

TEST(TofModel, MethodsThatNeedTruthSaySo) {
  PairObservations obs = Simulate({});
  obs.reference.clear();
  TofModel model({"cm"});
  CalibrationOptions o;
  Result<CalibrationResult> r = Calibrate(model, obs, o);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("truth"), std::string::npos);
  o.method = Method::kNone;
  EXPECT_TRUE(Calibrate(model, obs, o).ok());
}

TEST(TofModel, RoleWiseMethodsRefuseTiedRoles) {
  const PairObservations obs = Simulate({});
  TofModel model({"cm", true, false});
  for (Method m : {Method::kMean, Method::kIterative}) {
    CalibrationOptions o;
    o.method = m;
    Result<CalibrationResult> r = Calibrate(model, obs, o);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument);
  }
}

TEST(TofModel, MeanCalibratesReceiversOnlyAndUniformSharesOneSet) {
  const PairObservations obs = Simulate({});
  TofModel model({"cm"});
  const CalibrationResult mean = Fit(model, obs, Method::kMean);
  const CalibrationResult uniform = Fit(model, obs, Method::kUniform);
  for (int32_t d = 0; d < obs.devices.size(); ++d) {
    EXPECT_EQ(mean.values.status(d, Slot::kTxBias), ParameterStatus::kDefault);
    EXPECT_EQ(mean.values.value(d, Slot::kTxGain), 0.5);
    EXPECT_EQ(mean.values.status(d, Slot::kRxGain),
              ParameterStatus::kEstimated);
    for (int s = 0; s < 4; ++s) {
      EXPECT_EQ(uniform.values.value(d, s), uniform.values.value(0, s));
    }
  }
}

TEST(TofModel, RepeatedMeasurementsCountAsSuch) {
  // Every row twice is the same fit as every row once with weight 2, and the
  // statistics count every row.
  const PairObservations once = Simulate({});
  PairObservations twice = once;
  PairObservations weighted = once;
  weighted.weight.assign(once.size(), 1.0);
  for (int64_t i = 0; i < once.size(); ++i) {
    twice.source.push_back(once.source[i]);
    twice.target.push_back(once.target[i]);
    twice.value.push_back(once.value[i]);
    twice.reference.push_back(once.reference[i]);
    twice.input_row.push_back(once.size() + i);
    weighted.weight[i] = 2.0;
  }
  TofModel model({"cm"});
  const CalibrationResult a = Fit(model, twice, Method::kJoint);
  EXPECT_EQ(a.statistics.observations, 2 * once.size());
  EXPECT_EQ(a.statistics.degrees_of_freedom, 2 * once.size() - (4 * 32 - 2));
  const CalibrationResult b = Fit(model, weighted, Method::kJoint);
  for (int32_t d = 0; d < once.devices.size(); ++d) {
    for (int s = 0; s < 4; ++s) {
      EXPECT_NEAR(a.values.value(d, s), b.values.value(d, s),
                  1e-8 * (1 + std::abs(b.values.value(d, s))));
    }
  }
}

}  // namespace
}  // namespace macrocal::ranging
