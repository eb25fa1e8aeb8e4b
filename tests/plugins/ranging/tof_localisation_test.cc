// Joint localisation and calibration (fit --positions) with the
// time-of-flight model: on noise-free simulations the anchors and the
// readings give back every position and every distance; with every device
// anchored it is the joint fit; too few anchors are refused in terms of
// what they leave free.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "macrocal/calibration.h"
#include "macrocal/localisation.h"
#include "ranging/rssi_model.h"
#include "ranging/tof_model.h"
#include "ranging/tof_simulator.h"

namespace macrocal::ranging {
namespace {

struct Network {
  Simulation sim;
  PairObservations obs;
};

Network Simulate(Layout layout, int64_t devices = 0) {
  SimulationOptions so;
  so.layout = layout;
  so.noise_free = true;
  if (devices > 0) so.devices = devices;
  Result<Simulation> sim = SimulateTof(so);
  EXPECT_TRUE(sim.ok()) << sim.status().message();
  Network n{*sim, SimulationToObservations(*sim)};
  return n;
}

// The true positions of the named devices (indices into sim.devices).
KnownPositions Anchors(const Simulation& sim, const std::vector<int>& which) {
  KnownPositions k;
  k.name = "anchors.csv";
  for (int i : which) {
    k.device.push_back(sim.devices[i].id);
    k.coordinates.push_back(sim.devices[i].x_cm);
    k.coordinates.push_back(sim.devices[i].y_cm);
    k.line.push_back(static_cast<int64_t>(k.device.size()) + 1);
  }
  return k;
}

std::unique_ptr<Model> Tof() {
  Result<std::unique_ptr<Model>> m = TofModel::Create({{"unit", "cm"}});
  EXPECT_TRUE(m.ok());
  return std::move(m).value();
}

bool HasNote(const CalibrationResult& r, const std::string& text) {
  for (const std::string& n : r.notes) {
    if (n.find(text) != std::string::npos) return true;
  }
  return false;
}

// Every estimated position within `tolerance` of the truth (registry
// order = simulation order); returns how many were estimated.
int ExpectPositions(const Network& n, const PositionEstimates& p,
                    double tolerance) {
  int estimated = 0;
  for (int32_t d = 0; d < p.num_devices(); ++d) {
    const int32_t i = n.obs.devices.Find(n.sim.devices[d].id);
    if (p.status[i] == PositionStatus::kUnidentified) continue;
    estimated += p.status[i] == PositionStatus::kEstimated;
    EXPECT_NEAR(p.position[2 * i], n.sim.devices[d].x_cm, tolerance)
        << n.sim.devices[d].id;
    EXPECT_NEAR(p.position[2 * i + 1], n.sim.devices[d].y_cm, tolerance)
        << n.sim.devices[d].id;
  }
  return estimated;
}

TEST(TofLocalisation, ThreeAnchorsRecoverTheCalamariTestbed) {
  const Network n = Simulate(Layout::kCalamari);
  const std::unique_ptr<Model> tof = Tof();
  // Corners n0 (0, 0), n7 (210, 0) and n24 (0, 90) of the 8 × 4 grid.
  Result<LocalisationResult> r = CalibrateWithPositions(
      *tof, n.obs, Anchors(n.sim, {0, 7, 24}), CalibrationOptions());
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(ExpectPositions(n, r->positions, 1e-6), 29);
  const std::vector<double> d = tof->Calibrate(n.obs, r->calibration.values);
  for (int64_t i = 0; i < n.obs.size(); ++i) {
    EXPECT_NEAR(d[i], n.obs.reference[i], 1e-6) << "row " << i;
  }
  EXPECT_TRUE(HasNote(r->calibration, "3 anchors from anchors.csv"));
  EXPECT_TRUE(HasNote(r->calibration, "the graph with its anchors is rigid"));
  // σ of the positions is there (a posteriori, tiny on noise-free data).
  for (int32_t k = 0; k < r->positions.num_devices(); ++k) {
    if (r->positions.status[k] != PositionStatus::kEstimated) continue;
    EXPECT_TRUE(std::isfinite(r->positions.sigma[2 * k]));
  }
}

TEST(TofLocalisation, FourAnchorsRecoverASparseRandomNetwork) {
  // 200 devices with ~17 rows each: the start is poor (positions tens of
  // cm off from the uncalibrated distances); the rounds of calibration
  // and positions in turn and the joint fit bring back the positions.
  const Network n = Simulate(Layout::kRandom, 200);
  const std::unique_ptr<Model> tof = Tof();
  Result<LocalisationResult> r = CalibrateWithPositions(
      *tof, n.obs, Anchors(n.sim, {0, 50, 100, 150}), CalibrationOptions());
  ASSERT_TRUE(r.ok()) << r.status().message();
  // A few weakly linked devices are unidentified (a weak corner); every
  // other position is exact.
  EXPECT_GE(ExpectPositions(n, r->positions, 1e-5), 190);
  EXPECT_LT(r->calibration.statistics.rms_residual, 1e-8);
}

TEST(TofLocalisation, EveryDeviceAnchoredIsTheJointFit) {
  SimulationOptions so;  // with the unmodelled effects: residuals remain
  const Simulation noisy = *SimulateTof(so);
  const PairObservations obs = SimulationToObservations(noisy);
  const std::unique_ptr<Model> tof = Tof();
  std::vector<int> all(noisy.devices.size());
  for (size_t i = 0; i < all.size(); ++i) all[i] = static_cast<int>(i);
  Result<LocalisationResult> located = CalibrateWithPositions(
      *tof, obs, Anchors(noisy, all), CalibrationOptions());
  ASSERT_TRUE(located.ok()) << located.status().message();
  Result<CalibrationResult> joint = Calibrate(*tof, obs, CalibrationOptions());
  ASSERT_TRUE(joint.ok());
  const std::vector<double> a =
      tof->Calibrate(obs, located->calibration.values);
  const std::vector<double> b = tof->Calibrate(obs, joint->values);
  for (int64_t i = 0; i < obs.size(); ++i) EXPECT_NEAR(a[i], b[i], 1e-8);
  EXPECT_NEAR(located->calibration.statistics.rms_residual,
              joint->statistics.rms_residual, 1e-9);
}

TEST(TofLocalisation, TooFewAnchorsSayWhatTheyLeaveFree) {
  const Network n = Simulate(Layout::kCalamari);
  const std::unique_ptr<Model> tof = Tof();
  struct Case {
    std::vector<int> anchors;
    std::string text;
  } cases[] = {
      {{0, 7}, "has 2 anchors (n0, n7) on one line: reflecting"},
      {{0, 1, 2}, "has 3 anchors (n0, n1, n2) on one line"},
      {{9}, "has 1 anchor (n9): rotating the other positions about it"},
  };
  for (const Case& c : cases) {
    Result<LocalisationResult> r = CalibrateWithPositions(
        *tof, n.obs, Anchors(n.sim, c.anchors), CalibrationOptions());
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.status().code(), StatusCode::kUnidentifiable);
    EXPECT_NE(r.status().message().find(c.text), std::string::npos)
        << r.status().message();
    EXPECT_NE(r.status().message().find("at least 3 anchors not on one line"),
              std::string::npos);
  }
  // A second component without an anchor: its devices cannot be placed.
  PairObservations two = n.obs;
  const int32_t extra_a = two.devices.Intern("far-a");
  const int32_t extra_b = two.devices.Intern("far-b");
  two.source.push_back(extra_a);
  two.target.push_back(extra_b);
  two.value.push_back(100);
  two.reference.push_back(90);
  two.input_row.push_back(two.size());
  Result<LocalisationResult> r = CalibrateWithPositions(
      *tof, two, Anchors(n.sim, {0, 7, 24}), CalibrationOptions());
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("of 2 devices with far-a has no anchor"),
            std::string::npos)
      << r.status().message();
}

TEST(TofLocalisation, ADeviceWithOnePartnerIsNotPlaced) {
  // n5 keeps only its rows with n4: it can turn about n4.
  const Network n = Simulate(Layout::kCalamari);
  const int32_t n4 = n.obs.devices.Find("n4"), n5 = n.obs.devices.Find("n5");
  std::vector<uint8_t> keep(n.obs.size(), 1);
  for (int64_t i = 0; i < n.obs.size(); ++i) {
    const int32_t s = n.obs.source[i], t = n.obs.target[i];
    if ((s == n5 || t == n5) && s != n4 && t != n4) keep[i] = 0;
  }
  const PairObservations obs = n.obs.Subset(keep);
  const std::unique_ptr<Model> tof = Tof();
  Result<LocalisationResult> r = CalibrateWithPositions(
      *tof, obs, Anchors(n.sim, {0, 7, 24, 31}), CalibrationOptions());
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_TRUE(HasNote(r->calibration,
                      "is not rigid: 1 of 56 coordinate directions change no "
                      "distance, moving 1 device(s) (n5)"));
  EXPECT_TRUE(HasNote(r->calibration, "no more directed pairs than their 6"));
  EXPECT_EQ(r->positions.status[n5], PositionStatus::kUnidentified);
  EXPECT_TRUE(std::isnan(r->positions.position[2 * n5]));
  const Network rest{n.sim, obs};
  EXPECT_EQ(ExpectPositions(rest, r->positions, 1e-6), 27);
}

TEST(TofLocalisation, AWholeDeviceHoldHoldsItsCalibrationNotItsPosition) {
  const Network n = Simulate(Layout::kCalamari);
  const std::unique_ptr<Model> tof = Tof();
  CalibrationOptions options;
  // n9 held at its defaults, n0 (an anchor) too: both keep their positions.
  options.hold.push_back(HeldParameter{"n9", "", std::nan("")});
  options.hold.push_back(HeldParameter{"n0", "", std::nan("")});
  Result<LocalisationResult> r = CalibrateWithPositions(
      *tof, n.obs, Anchors(n.sim, {0, 7, 24, 31}), options);
  ASSERT_TRUE(r.ok()) << r.status().message();
  const int32_t n9 = n.obs.devices.Find("n9");
  EXPECT_EQ(r->positions.status[n9], PositionStatus::kEstimated);
  EXPECT_GT(r->positions.position[2 * n9], 10.0);  // not pinned at 0
  for (int s = 0; s < tof->num_parameters(); ++s) {
    EXPECT_EQ(r->calibration.values.status(n9, s), ParameterStatus::kAnchored);
    EXPECT_EQ(r->calibration.values.value(n9, s),
              tof->parameters()[s].default_value);
  }
}

TEST(TofLocalisation, AnchorsInAnotherUnitGetANote) {
  // Positions in metres for readings in cm: the fit runs, with a note.
  const Network n = Simulate(Layout::kCalamari);
  const std::unique_ptr<Model> tof = Tof();
  KnownPositions metres = Anchors(n.sim, {0, 7, 24, 31});
  for (double& c : metres.coordinates) c /= 100;
  Result<LocalisationResult> r =
      CalibrateWithPositions(*tof, n.obs, metres, CalibrationOptions());
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_TRUE(HasNote(r->calibration,
                      "check that the positions file is in the unit of the "
                      "truth"));
  // In the right unit, no such note.
  r = CalibrateWithPositions(*tof, n.obs, Anchors(n.sim, {0, 7, 24, 31}),
                             CalibrationOptions());
  ASSERT_TRUE(r.ok());
  EXPECT_FALSE(HasNote(r->calibration, "check that the positions file"));
}

TEST(TofLocalisation, AMistypedAnchorIsNamedWhenTheRestDoNotSuffice) {
  const Network n = Simulate(Layout::kCalamari);
  const std::unique_ptr<Model> tof = Tof();
  KnownPositions k = Anchors(n.sim, {0, 7, 24});
  k.device[2] = "n99";
  Result<LocalisationResult> r =
      CalibrateWithPositions(*tof, n.obs, k, CalibrationOptions());
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find(
                "1 device(s) of anchors.csv are in no observation and were "
                "left out (n99)"),
            std::string::npos)
      << r.status().message();
}

TEST(TofLocalisation, RefusesOtherMethodsAndModelsWithoutDistances) {
  const Network n = Simulate(Layout::kCalamari);
  const std::unique_ptr<Model> tof = Tof();
  CalibrationOptions uniform;
  uniform.method = Method::kUniform;
  Result<LocalisationResult> r =
      CalibrateWithPositions(*tof, n.obs, Anchors(n.sim, {0, 7, 24}), uniform);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("use --method joint"), std::string::npos);
  Result<std::unique_ptr<Model>> rss = RssiModel::Create({{"output", "rss"}});
  ASSERT_TRUE(rss.ok());
  r = CalibrateWithPositions(**rss, n.obs, Anchors(n.sim, {0, 7, 24}),
                             CalibrationOptions());
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("are not distances"), std::string::npos);
}

TEST(TofLocalisation, ReferenceSlopesAgreeWithCentralDifferences) {
  const Network n = Simulate(Layout::kCalamari);
  const std::unique_ptr<Model> tof = Tof();
  const ParameterValues at = DefaultValues(*tof, n.obs.devices.size());
  std::vector<double> exact, numeric;
  ASSERT_TRUE(tof->ReferenceSlopes(n.obs, at, &exact).ok());
  ASSERT_TRUE(tof->Model::ReferenceSlopes(n.obs, at, &numeric).ok());
  ASSERT_EQ(exact.size(), numeric.size());
  for (size_t i = 0; i < exact.size(); ++i) {
    EXPECT_EQ(exact[i], -1.0);
    EXPECT_NEAR(numeric[i], -1.0, 1e-8);
  }
  // RSSI = P_T + G_R − 10 η log10(d): ∂residual/∂d = −10 η / (d ln 10).
  Result<std::unique_ptr<Model>> rssi =
      RssiModel::Create(nlohmann::json::object());
  ASSERT_TRUE(rssi.ok());
  PairObservations obs = n.obs;
  for (double& v : obs.value) v = -60;  // dBm
  const ParameterValues r_at = DefaultValues(**rssi, obs.devices.size());
  ASSERT_TRUE((*rssi)->ReferenceSlopes(obs, r_at, &numeric).ok());
  for (int64_t i = 0; i < obs.size(); ++i) {
    const double d = obs.reference[i];
    EXPECT_NEAR(numeric[i], -10 * 2.0 / (d * std::log(10.0)),
                1e-6 * std::abs(numeric[i]));
  }
}

}  // namespace
}  // namespace macrocal::ranging
