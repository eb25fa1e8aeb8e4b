// Auto-calibration (fit --method auto, paper §9) of the time-of-flight
// model: the quadratic program with every distance known is the joint
// least-squares fit; without them its optimum satisfies every triangle
// inequality and reports what symmetric pairs cannot see.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include "macrocal/calibration.h"
#include "macrocal/triangles.h"
#include "ranging/rssi_model.h"
#include "ranging/tof_model.h"
#include "ranging/tof_simulator.h"

namespace macrocal::ranging {
namespace {

PairObservations Calamari(bool noise_free) {
  SimulationOptions so;
  so.noise_free = noise_free;
  Result<Simulation> sim = SimulateTof(so);
  EXPECT_TRUE(sim.ok()) << sim.status().message();
  return SimulationToObservations(*sim);
}

// The mean of `slot` over the devices whose status there is kEstimated,
// leaving out `skip` (−1: none).
double MeanEstimated(const CalibrationResult& r, int slot, int32_t skip = -1) {
  double sum = 0;
  int count = 0;
  for (int32_t d = 0; d < r.values.num_devices(); ++d) {
    if (d == skip || r.values.status(d, slot) != ParameterStatus::kEstimated) {
      continue;
    }
    sum += r.values.value(d, slot);
    ++count;
  }
  return count > 0 ? sum / count : std::numeric_limits<double>::quiet_NaN();
}

// The calibrated distance of every directed pair (one reading each).
std::map<std::pair<int32_t, int32_t>, double> Directed(
    const PairObservations& obs, const std::vector<double>& d) {
  std::map<std::pair<int32_t, int32_t>, double> directed;
  for (int64_t i = 0; i < obs.size(); ++i) {
    directed[{obs.source[i], obs.target[i]}] = d[i];
  }
  return directed;
}

// Checks the triangle inequality, all rotations, on the pair means of every
// triangle of observed pairs; returns how many triangles there are.
size_t ExpectEveryTriangleHolds(
    int32_t num_devices,
    const std::map<std::pair<int32_t, int32_t>, double>& directed) {
  std::vector<std::pair<int32_t, int32_t>> edges;
  for (const auto& [pair, value] : directed) edges.push_back(pair);
  const auto mean = [&](int32_t a, int32_t b) {
    return 0.5 * (directed.at({a, b}) + directed.at({b, a}));
  };
  const auto triangles = Triangles(num_devices, edges);
  for (const auto& [a, b, c] : triangles) {
    const double ab = mean(a, b), bc = mean(b, c), ac = mean(a, c);
    EXPECT_GE(ab + bc - ac, -1e-6) << a << " " << b << " " << c;
    EXPECT_GE(ab + ac - bc, -1e-6) << a << " " << b << " " << c;
    EXPECT_GE(ac + bc - ab, -1e-6) << a << " " << b << " " << c;
  }
  return triangles.size();
}

CalibrationResult Fit(const PairObservations& obs, Method method) {
  const TofModel model({"cm"});
  CalibrationOptions o;
  o.method = method;
  Result<CalibrationResult> r = Calibrate(model, obs, o);
  EXPECT_TRUE(r.ok()) << r.status().message();
  return r.ok() ? std::move(r).value() : CalibrationResult{};
}

TEST(TofAutoCalibration, WithEveryDistanceKnownItIsTheJointFit) {
  const PairObservations obs = Calamari(false);
  const TofModel model({"cm"});
  const CalibrationResult automatic = Fit(obs, Method::kAuto);
  const CalibrationResult joint = Fit(obs, Method::kJoint);
  const std::vector<double> a = model.Calibrate(obs, automatic.values);
  const std::vector<double> j = model.Calibrate(obs, joint.values);
  ASSERT_EQ(a.size(), j.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_NEAR(a[i], j[i], 1e-6 * std::abs(j[i])) << "row " << i;
  }
  EXPECT_NEAR(automatic.statistics.rms_residual, joint.statistics.rms_residual,
              1e-9 * joint.statistics.rms_residual);
  ASSERT_FALSE(automatic.stages.empty());
  EXPECT_NE(automatic.stages[0].find("joint least-squares"), std::string::npos);
}

TEST(TofAutoCalibration, WithoutDistancesTheOptimumIsConsistentAndMetric) {
  PairObservations obs = Calamari(true);
  obs.reference.clear();  // no truth: the uncontrolled environment
  const TofModel model({"cm"});
  const CalibrationResult r = Fit(obs, Method::kAuto);
  const std::vector<double> d = model.Calibrate(obs, r.values);
  const auto directed = Directed(obs, d);
  // Noise-free readings: the two directions of every pair can agree
  // exactly, and the optimum makes them agree far better than the raw
  // readings do.
  double raw = 0, calibrated = 0;
  for (int64_t i = 0; i < obs.size(); ++i) {
    const auto other = directed.find({obs.target[i], obs.source[i]});
    ASSERT_NE(other, directed.end());
    calibrated = std::max(calibrated, std::abs(d[i] - other->second));
    for (int64_t k = 0; k < obs.size(); ++k) {
      if (obs.source[k] == obs.target[i] && obs.target[k] == obs.source[i]) {
        raw = std::max(raw, std::abs(obs.value[i] - obs.value[k]));
      }
    }
  }
  EXPECT_LT(calibrated, 1e-3 * raw) << "raw asymmetry " << raw;
  // Every triangle inequality holds on the pair means.
  EXPECT_EQ(ExpectEveryTriangleHolds(obs.devices.size(), directed), 4960u);
  // What symmetric pairs cannot see is named, in parameter terms.
  bool named = false;
  for (const std::string& note : r.notes) {
    named |= note.find("do not see tx_bias + rx_bias on 32 of 32 devices") !=
             std::string::npos;
  }
  EXPECT_TRUE(named);
  EXPECT_NE(r.stages.at(0).find("14880 constraints"), std::string::npos)
      << r.stages.at(0);
}

TEST(TofAutoCalibration, KnownDistancesOnAFewDevicesFixWhatPairsCannotSee) {
  // Noise-free readings, the distances known only on the rows of 4 of the
  // 32 devices (236 of 992 rows): what consistency cannot see (each
  // device's tx_bias + rx_bias, the scale) is fixed through them, and every
  // calibrated distance is the truth.
  PairObservations obs = Calamari(true);
  const std::vector<double> truth = obs.reference;
  int64_t known = 0;
  for (int64_t i = 0; i < obs.size(); ++i) {
    const bool anchor = obs.source[i] < 4 || obs.target[i] < 4;
    if (!anchor) obs.reference[i] = std::numeric_limits<double>::quiet_NaN();
    known += anchor;
  }
  ASSERT_EQ(known, 236);
  const TofModel model({"cm"});
  const CalibrationResult r = Fit(obs, Method::kAuto);
  const std::vector<double> d = model.Calibrate(obs, r.values);
  for (int64_t i = 0; i < obs.size(); ++i) {
    EXPECT_NEAR(d[i], truth[i], 1e-4 * truth[i]) << "row " << i;
  }
  EXPECT_NE(r.stages.at(0).find("236 rows with a known distance"),
            std::string::npos)
      << r.stages.at(0);
  // Without the known distances it is not recovered.
  obs.reference.clear();
  const std::vector<double> blind =
      model.Calibrate(obs, Fit(obs, Method::kAuto).values);
  double worst = 0;
  for (int64_t i = 0; i < obs.size(); ++i) {
    worst = std::max(worst, std::abs(blind[i] - truth[i]) / truth[i]);
  }
  EXPECT_GT(worst, 0.05);
}

TEST(TofAutoCalibration, ADeviceInNoPairSeenBothWaysIsUnidentified) {
  PairObservations all = Calamari(false);
  all.reference.clear();
  const int32_t lonely = all.devices.Find("n31");
  ASSERT_GE(lonely, 0);
  PairObservations obs;
  obs.devices = all.devices;
  for (int64_t i = 0; i < all.size(); ++i) {
    if (all.target[i] == lonely) continue;  // n31 only ever transmits
    obs.source.push_back(all.source[i]);
    obs.target.push_back(all.target[i]);
    obs.value.push_back(all.value[i]);
    obs.input_row.push_back(all.input_row[i]);
  }
  const CalibrationResult r = Fit(obs, Method::kAuto);
  for (int s = 0; s < 4; ++s) {
    EXPECT_EQ(r.values.status(lonely, s), ParameterStatus::kUnidentified);
    EXPECT_EQ(r.values.status(0, s), ParameterStatus::kEstimated);
  }
  // The device in no data term takes no part in the held mean gains.
  EXPECT_NEAR(MeanEstimated(r, TofModel::kTxGain), 0.5, 1e-8);
  EXPECT_NEAR(MeanEstimated(r, TofModel::kRxGain), 0.5, 1e-8);
}

TEST(TofAutoCalibration, OnNoisyReadingsTheActiveTrianglesAreFoundAndHold) {
  // The default simulation breaks the triangle inequality in its raw
  // readings: constraint generation needs more than one round, some
  // constraints end active, and every one holds at the optimum.
  PairObservations obs = Calamari(false);
  obs.reference.clear();
  const TofModel model({"cm"});
  const CalibrationResult r = Fit(obs, Method::kAuto);
  const std::string& stage = r.stages.at(0);
  const size_t at = stage.find(" active at the optimum");
  ASSERT_NE(at, std::string::npos) << stage;
  const size_t from = stage.rfind(' ', at - 1) + 1;
  EXPECT_GT(std::stoi(stage.substr(from, at - from)), 0) << stage;
  EXPECT_EQ(r.statistics.backend.find("in 1 rounds"), std::string::npos)
      << r.statistics.backend;
  EXPECT_EQ(
      ExpectEveryTriangleHolds(obs.devices.size(),
                               Directed(obs, model.Calibrate(obs, r.values))),
      4960u);
  EXPECT_NEAR(MeanEstimated(r, TofModel::kTxGain), 0.5, 1e-8);
  EXPECT_NEAR(MeanEstimated(r, TofModel::kRxGain), 0.5, 1e-8);
}

TEST(TofAutoCalibration, APriorOnOneDeviceLeavesTheOthersMeanHeld) {
  PairObservations obs = Calamari(false);
  obs.reference.clear();
  const TofModel model({"cm"});
  CalibrationOptions o;
  o.method = Method::kAuto;
  o.priors.push_back({"n0", "tx_gain", 0.7, 1e-5});
  Result<CalibrationResult> r = Calibrate(model, obs, o);
  ASSERT_TRUE(r.ok()) << r.status().message();
  const int32_t n0 = obs.devices.Find("n0");
  EXPECT_NEAR(r->values.value(n0, TofModel::kTxGain), 0.7, 1e-3);
  EXPECT_NEAR(MeanEstimated(*r, TofModel::kTxGain, n0), 0.5, 1e-8);
  EXPECT_NEAR(MeanEstimated(*r, TofModel::kRxGain), 0.5, 1e-8);
}

TEST(TofAutoCalibration, ANonMetricModelIsRefused) {
  // The rssi model predicts received power, not a distance.
  Result<std::unique_ptr<Model>> rssi =
      RssiModel::Create(nlohmann::json::object());
  ASSERT_TRUE(rssi.ok()) << rssi.status().message();
  CalibrationOptions o;
  o.method = Method::kAuto;
  const Result<CalibrationResult> r = Calibrate(**rssi, Calamari(false), o);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("predictions are distances"),
            std::string::npos)
      << r.status().message();
}

}  // namespace
}  // namespace macrocal::ranging
