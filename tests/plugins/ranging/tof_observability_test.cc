// Observability and gauge policies through the TOF model: the per-component
// rank report, named null directions, roles never played, split networks,
// holds, anchors and priors.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <tuple>
#include <vector>

#include "macrocal/calibration.h"
#include "ranging/tof_model.h"
#include "ranging/tof_simulator.h"
#include "testing/pair_rows.h"

namespace macrocal::ranging {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;
using Slot = TofModel::Slot;

using macrocal::testing::Rows;

PairObservations Testbed(uint64_t seed, bool noise_free) {
  SimulationOptions so;
  so.seed = seed;
  so.noise_free = noise_free;
  Result<Simulation> sim = SimulateTof(so);
  EXPECT_TRUE(sim.ok());
  return SimulationToObservations(*sim);
}

std::string AllNotes(const CalibrationResult& r) {
  std::string all;
  for (const std::string& n : r.notes) all += n + "\n";
  return all;
}

TEST(TofObservability, RankOfAFullTestbedIsUnknownsMinusTheDeclaredGauge) {
  const TofModel model({"cm"});
  const PairObservations obs = Testbed(1, false);
  const CalibrationResult r = *Calibrate(model, obs, {});
  ASSERT_EQ(r.gauge.size(), 1u);
  EXPECT_EQ(r.gauge[0].unknowns, 4 * obs.devices.size());
  EXPECT_EQ(r.gauge[0].rank, r.gauge[0].unknowns - 2);
  EXPECT_EQ(r.gauge[0].directions.size(), 2u);
  EXPECT_EQ(r.gauge[0].held, 0);
  EXPECT_EQ(r.gauge[0].unidentified, 0);
}

TEST(TofObservability,
     BipartiteNullDirectionIsNamedInParameterTermsWhenStrict) {
  std::vector<std::tuple<std::string, std::string, double, double>> rows;
  for (std::string x : {"a", "b"}) {
    for (std::string y : {"c", "d"}) {
      rows.emplace_back(x, y, 12.0, 10.0);
      rows.emplace_back(y, x, 12.5, 10.0);
    }
  }
  const TofModel model({"m", /*tie_tx_rx=*/true, /*fixed_gain=*/true});
  CalibrationOptions strict;
  strict.strict = true;
  Result<CalibrationResult> r = Calibrate(model, Rows(rows), strict);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kUnidentifiable);
  // δ of one side up, the other side down, every prediction unchanged.
  EXPECT_THAT(r.status().message(),
              HasSubstr("together leaves every prediction unchanged"));
  EXPECT_THAT(r.status().message(), HasSubstr("by -1"));
  EXPECT_THAT(r.status().message(), HasSubstr("hold one of the parameters"));
  EXPECT_THAT(r.status().message(), Not(HasSubstr("--")));
}

TEST(TofObservability, HoldingOneParameterResolvesTheBipartiteNetwork) {
  std::vector<std::tuple<std::string, std::string, double, double>> rows;
  for (std::string x : {"a", "b"}) {
    for (std::string y : {"c", "d"}) {
      rows.emplace_back(x, y, 12.0, 10.0);
      rows.emplace_back(y, x, 12.5, 10.0);
    }
  }
  const TofModel model({"m", true, true});
  CalibrationOptions o;
  o.hold.push_back({"a", "tx_bias", -1.0});
  Result<CalibrationResult> r = Calibrate(model, Rows(rows), o);
  ASSERT_TRUE(r.ok()) << r.status().message();
  const PairObservations obs = Rows(rows);
  const int32_t a = obs.devices.Find("a"), c = obs.devices.Find("c");
  EXPECT_EQ(r->values.status(a, Slot::kTxBias), ParameterStatus::kAnchored);
  EXPECT_EQ(r->values.value(a, Slot::kTxBias), -1.0);
  EXPECT_EQ(r->values.value(a, Slot::kRxBias), -1.0) << "tied to tx_bias";
  // δ_a + δ_c explains the shorter pair of readings: 10 = 12 + δ_a + δ_c
  // and 10 = 12.5 + δ_c + δ_a on average → δ_c = −1.25 − δ_a.
  EXPECT_NEAR(r->values.value(c, Slot::kTxBias), -1.25, 1e-9);
}

TEST(TofObservability, ATransmitterNobodyHearsIsNamedWithTheFix) {
  PairObservations obs = Testbed(2, false);
  const int32_t x = obs.devices.Intern("listener");
  for (int32_t t = 0; t < 5; ++t) {
    obs.source.push_back(t);
    obs.target.push_back(x);
    obs.value.push_back(300.0 + 10 * t);
    obs.reference.push_back(280.0 + 10 * t);
    obs.input_row.push_back(obs.size());
  }
  const TofModel model({"cm"});
  const CalibrationResult r = *Calibrate(model, obs, {});
  EXPECT_EQ(r.values.status(x, Slot::kTxBias), ParameterStatus::kUnidentified);
  EXPECT_THAT(AllNotes(r), HasSubstr("never act as transmitter"));
  EXPECT_THAT(AllNotes(r), HasSubstr("(listener)"));
  EXPECT_EQ(r.gauge[0].unidentified, 2);
}

TEST(TofObservability, SplitNetworksAreNamedInANote) {
  PairObservations obs = Testbed(3, false);
  const PairObservations other = Testbed(4, false);
  for (int64_t i = 0; i < other.size(); ++i) {
    obs.source.push_back(
        obs.devices.Intern("b" + other.devices.name(other.source[i])));
    obs.target.push_back(
        obs.devices.Intern("b" + other.devices.name(other.target[i])));
    obs.value.push_back(other.value[i]);
    obs.reference.push_back(other.reference[i]);
    obs.input_row.push_back(obs.size());
  }
  const TofModel model({"cm"});
  const CalibrationResult r = *Calibrate(model, obs, {});
  EXPECT_EQ(r.gauge.size(), 2u);
  EXPECT_THAT(AllNotes(r), HasSubstr("form 2 separate groups"));
}

TEST(TofGaugePolicies, AnchoringAReferenceDeviceMatchesTheReferenceGauge) {
  // Holding B_T and G_T of the reference at their defaults is the
  // reference gauge: same values, and the component reports no gauge left.
  const TofModel model({"cm"});
  const PairObservations obs = Testbed(5, false);
  CalibrationOptions ref;
  ref.gauge = GaugePolicy::kReference;
  const CalibrationResult by_gauge = *Calibrate(model, obs, ref);
  const std::string device = by_gauge.gauge[0].reference;
  CalibrationOptions held;
  held.hold.push_back({device, "tx_bias", std::nan("")});
  held.hold.push_back({device, "tx_gain", std::nan("")});
  const CalibrationResult by_hold = *Calibrate(model, obs, held);
  ASSERT_EQ(by_hold.gauge.size(), 1u);
  EXPECT_TRUE(by_hold.gauge[0].directions.empty());
  EXPECT_EQ(by_hold.gauge[0].determined.size(), 2u);
  EXPECT_THAT(by_hold.gauge[0].determined[0], HasSubstr("held parameters"));
  for (int32_t d = 0; d < obs.devices.size(); ++d) {
    for (int s = 0; s < 4; ++s) {
      EXPECT_NEAR(by_hold.values.value(d, s), by_gauge.values.value(d, s),
                  1e-9 * (1 + std::abs(by_gauge.values.value(d, s))));
    }
  }
  // σ agree too, pinned vs anchored (σ 0 vs not available).
  const int32_t r = obs.devices.Find(device);
  EXPECT_TRUE(std::isnan(by_hold.uncertainty.Sigma(r, Slot::kTxBias)));
  EXPECT_EQ(by_gauge.uncertainty.Sigma(r, Slot::kTxBias), 0.0);
  EXPECT_NEAR(by_hold.uncertainty.Sigma(r, Slot::kRxGain),
              by_gauge.uncertainty.Sigma(r, Slot::kRxGain), 1e-9);
}

TEST(TofGaugePolicies, HoldingAParameterKindFixesItOnEveryDevice) {
  const TofModel model({"cm"});
  const PairObservations obs = Testbed(6, false);
  CalibrationOptions o;
  o.hold.push_back({"", "rx_gain", 0.5});
  const CalibrationResult r = *Calibrate(model, obs, o);
  for (int32_t d = 0; d < obs.devices.size(); ++d) {
    EXPECT_EQ(r.values.value(d, Slot::kRxGain), 0.5);
    EXPECT_EQ(r.values.status(d, Slot::kRxGain), ParameterStatus::kAnchored);
    EXPECT_EQ(r.values.status(d, Slot::kTxGain), ParameterStatus::kEstimated);
  }
  // The gain direction is gone, the bias direction remains.
  ASSERT_EQ(r.gauge.size(), 1u);
  EXPECT_EQ(r.gauge[0].directions.size(), 1u);
}

TEST(TofGaugePolicies, TightPriorsActLikeAnchorsAndLoosePriorsOnlyFixTheGauge) {
  const TofModel model({"cm"});
  const PairObservations obs = Testbed(7, false);
  const CalibrationResult plain = *Calibrate(model, obs, {});
  const std::string device = obs.devices.name(0);
  // A tight prior on B_T and G_T of one device: the reference gauge at
  // those values, to the prior's precision.
  CalibrationOptions tight;
  tight.priors.push_back({device, "tx_bias", 2.0, 1e-9});
  tight.priors.push_back({device, "tx_gain", 0.45, 1e-12});
  const CalibrationResult t = *Calibrate(model, obs, tight);
  ASSERT_EQ(t.gauge.size(), 1u);
  EXPECT_TRUE(t.gauge[0].directions.empty());
  EXPECT_THAT(t.gauge[0].determined[0], HasSubstr("priors"));
  EXPECT_NEAR(t.values.value(0, Slot::kTxBias), 2.0, 1e-6);
  EXPECT_EQ(t.statistics.priors, 2);
  // Predictions are gauge-free: the same as the plain fit's.
  const auto a = model.Calibrate(obs, plain.values);
  const auto b = model.Calibrate(obs, t.values);
  for (int64_t i = 0; i < obs.size(); ++i) EXPECT_NEAR(a[i], b[i], 1e-6);
  // A prior on every device's tx_bias: the common bias is pulled to the
  // prior mean, predictions still unchanged (the prior only sees the gauge
  // direction and the devices' spread).
  CalibrationOptions loose;
  loose.priors.push_back({"", "tx_bias", 0.0, 100.0});
  const CalibrationResult l = *Calibrate(model, obs, loose);
  EXPECT_EQ(l.statistics.priors, obs.devices.size());
  const auto c = model.Calibrate(obs, l.values);
  double worst = 0;
  for (int64_t i = 0; i < obs.size(); ++i) {
    worst = std::max(worst, std::abs(a[i] - c[i]));
  }
  EXPECT_LT(worst, 0.5) << "cm; a weak prior barely moves predictions";
}

TEST(TofGaugePolicies, BadHoldsAndPriorsAreClearErrors) {
  const TofModel model({"cm"});
  const PairObservations obs = Testbed(8, false);
  CalibrationOptions o;
  o.hold.push_back({"nosuch", "tx_bias", 0.0});
  Result<CalibrationResult> r = Calibrate(model, obs, o);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kNotFound);
  EXPECT_THAT(r.status().message(), HasSubstr("'nosuch'"));
  o.hold = {{"", "tx_offset", 0.0}};
  r = Calibrate(model, obs, o);
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(r.status().message(), HasSubstr("tx_bias, rx_bias"));
  o.hold.clear();
  o.priors = {{"", "tx_bias", 0.0, 0.0}};
  r = Calibrate(model, obs, o);
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(r.status().message(), HasSubstr("sigma"));
}

}  // namespace
}  // namespace macrocal::ranging
