// RssiModel: known answers from simulation (recovery of P_T, G_R, η), the
// declared and verified gauge, global vs per-receiver η, the calibration
// function's round trip, every method through the core, options and bad
// input.
#include "ranging/rssi_model.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "macrocal/calibration.h"
#include "macrocal/comparison.h"
#include "macrocal/csv_table.h"
#include "macrocal/pair_observation_io.h"
#include "ranging/rssi_simulator.h"

namespace macrocal::ranging {
namespace {

using ::testing::HasSubstr;
using S = RssiModel::Slot;

RssiModel Global() { return RssiModel({}); }
RssiModel PerReceiver() {
  RssiOptions o;
  o.exponent = ExponentMode::kPerReceiver;
  return RssiModel(o);
}

TEST(RssiModel, DefaultTransmitPowerIsFreeSpaceLossAt1m) {
  // FSPL(dB) = 20 log10(d/km) + 20 log10(f/MHz) + 32.4478 (textbook form).
  const double fspl = 20 * std::log10(1e-3) + 20 * std::log10(2440.0) + 32.4478;
  EXPECT_NEAR(FreeSpacePowerAt1m(0, 2440), -fspl, 1e-3);
  EXPECT_NEAR(FreeSpacePowerAt1m(4.5, 2405), 4.5 - 40.0705, 1e-3);
  const RssiModel m = Global();
  EXPECT_NEAR(m.default_tx_power(), -fspl, 1e-3);
  EXPECT_EQ(m.parameters()[S::kRxGain].default_value, 0.0);
  EXPECT_EQ(m.parameters()[S::kExponent].default_value, 2.0);
  EXPECT_EQ(m.calibrated_unit(), "m");
  EXPECT_EQ(m.residual_unit(), "dB");
  // Channel 11 is 2405 MHz, channel 26 2480 MHz.
  Result<std::unique_ptr<Model>> c26 =
      RssiModel::Create({{"channel", 26}, {"tx_power", 4.5}});
  ASSERT_TRUE(c26.ok()) << c26.status().message();
  EXPECT_NEAR((*c26)->parameters()[S::kTxPower].default_value,
              FreeSpacePowerAt1m(4.5, 2480), 1e-12);
  EXPECT_EQ((*c26)->options()["channel"], 26);
}

TEST(RssiModel, JointRecoversSimulatedParametersExactlyWithoutShadowing) {
  RssiSimulationOptions so;
  so.shadowing_db = 0;
  so.exponent = 2.7;
  const RssiSimulation sim = SimulateRssi(so);
  const RssiModel model = Global();
  Result<CalibrationResult> fit = Calibrate(model, sim.observations, {});
  ASSERT_TRUE(fit.ok()) << fit.status().message();
  const ParameterValues& v = fit->values;
  // Unknowns: 20 P_T + 20 G_R + one η, minus one gauge constraint.
  EXPECT_EQ(fit->statistics.unknowns, 40);
  ASSERT_EQ(fit->gauge.size(), 1u);
  EXPECT_THAT(fit->gauge[0].directions,
              ::testing::ElementsAre("tx_power + c, rx_gain - c"));
  for (int d = 0; d < so.devices; ++d) {
    EXPECT_NEAR(v.value(d, S::kExponent), 2.7, 1e-9);
    // Gauge-free combinations: differences of P_T, and P_T + G_R.
    EXPECT_NEAR(v.value(d, S::kTxPower) - v.value(0, S::kTxPower),
                sim.tx_power[d] - sim.tx_power[0], 1e-8);
    EXPECT_NEAR(v.value(d, S::kTxPower) + v.value(d, S::kRxGain),
                sim.tx_power[d] + sim.rx_gain[d], 1e-8);
  }
  // Sum-to-zero gauge: the deviations from the defaults along
  // (tx_power + c, rx_gain − c) sum to zero.
  double along = 0;
  for (int d = 0; d < so.devices; ++d) {
    along += (v.value(d, S::kTxPower) - model.default_tx_power()) -
             v.value(d, S::kRxGain);
  }
  EXPECT_NEAR(along, 0, 1e-8);
  // Reference gauge gives the same predictions.
  CalibrationOptions ref;
  ref.gauge = GaugePolicy::kReference;
  Result<CalibrationResult> fit2 = Calibrate(model, sim.observations, ref);
  ASSERT_TRUE(fit2.ok()) << fit2.status().message();
  const auto d1 = model.Calibrate(sim.observations, fit->values);
  const auto d2 = model.Calibrate(sim.observations, fit2->values);
  for (size_t i = 0; i < d1.size(); ++i) EXPECT_NEAR(d1[i], d2[i], 1e-9);
}

TEST(RssiModel, CalibrationFunctionRoundTripsToTheTrueDistance) {
  RssiSimulationOptions so;
  so.shadowing_db = 0;
  const RssiSimulation sim = SimulateRssi(so);
  const RssiModel model = Global();
  Result<CalibrationResult> fit = Calibrate(model, sim.observations, {});
  ASSERT_TRUE(fit.ok()) << fit.status().message();
  const std::vector<double> d = model.Calibrate(sim.observations, fit->values);
  for (int64_t i = 0; i < sim.observations.size(); ++i) {
    EXPECT_NEAR(d[i] / sim.observations.reference[i], 1.0, 1e-9);
  }
  // And by hand: one reading, d̂ = 10^((P_T + G_R − RSSI)/(10 η)).
  PairObservations one;
  one.devices.Intern("a");
  one.devices.Intern("b");
  one.source = {0};
  one.target = {1};
  one.value = {-65.0};
  ParameterValues v(2, {-40.0, 1.0, 2.5});
  EXPECT_NEAR(model.Calibrate(one, v)[0], std::pow(10.0, 26.0 / 25.0), 1e-12);
  v.value(1, S::kExponent) = 0.0;  // a non-physical η gives no estimate
  EXPECT_TRUE(std::isnan(model.Calibrate(one, v)[0]));
  v.value(1, S::kExponent) = 2.5;
  v.set_status(0, S::kTxPower, ParameterStatus::kUnidentified);
  EXPECT_TRUE(std::isnan(model.Calibrate(one, v)[0]));
}

TEST(RssiModel, ShadowedDataRecoverTheParametersWithinTheirNoise) {
  RssiSimulationOptions so;
  so.devices = 30;
  so.shadowing_db = 2.0;
  so.exponent = 1.8;
  so.seed = 7;
  const RssiSimulation sim = SimulateRssi(so);
  Result<CalibrationResult> fit = Calibrate(Global(), sim.observations, {});
  ASSERT_TRUE(fit.ok()) << fit.status().message();
  // 870 readings, σ = 2 dB: η to a few hundredths; P_T + G_R of a device
  // (gauge-free) rests on ≈ 58 readings and correlates with η: about
  // 0.5 dB, checked as an RMS over the devices and a 4σ bound on each.
  EXPECT_NEAR(fit->values.value(0, S::kExponent), 1.8, 0.08);
  double sq = 0;
  for (int d = 0; d < so.devices; ++d) {
    const double e = fit->values.value(d, S::kTxPower) +
                     fit->values.value(d, S::kRxGain) -
                     (sim.tx_power[d] + sim.rx_gain[d]);
    EXPECT_LT(std::abs(e), 2.0) << d;
    sq += e * e;
  }
  EXPECT_LT(std::sqrt(sq / so.devices), 0.8);
  EXPECT_NEAR(fit->statistics.rms_residual, 2.0, 0.2);
}

TEST(RssiModel, PerReceiverExponentsAreRecoveredAndBeatAGlobalOne) {
  RssiSimulationOptions so;
  so.shadowing_db = 0;
  so.exponent_sd = 0.3;
  const RssiSimulation sim = SimulateRssi(so);
  Result<CalibrationResult> per =
      Calibrate(PerReceiver(), sim.observations, {});
  ASSERT_TRUE(per.ok()) << per.status().message();
  for (int d = 0; d < so.devices; ++d) {
    EXPECT_NEAR(per->values.value(d, S::kExponent), sim.exponent[d], 1e-8);
  }
  EXPECT_LT(per->statistics.rms_residual, 1e-8);
  EXPECT_EQ(per->statistics.unknowns, 3 * so.devices - 1);
  Result<CalibrationResult> global = Calibrate(Global(), sim.observations, {});
  ASSERT_TRUE(global.ok()) << global.status().message();
  EXPECT_GT(global->statistics.rms_residual, 0.1);
  // On data with one η, per-receiver fits agree with it.
  so.exponent_sd = 0;
  const RssiSimulation same = SimulateRssi(so);
  per = Calibrate(PerReceiver(), same.observations, {});
  ASSERT_TRUE(per.ok()) << per.status().message();
  for (int d = 0; d < so.devices; ++d) {
    EXPECT_NEAR(per->values.value(d, S::kExponent), 2.0, 1e-8);
  }
}

TEST(RssiModel, FixedExponentStaysAtItsDefault) {
  RssiOptions o;
  o.exponent = ExponentMode::kFixed;
  o.exponent_default = 3.0;
  const RssiModel model(o);
  RssiSimulationOptions so;
  so.shadowing_db = 0;
  so.exponent = 3.0;
  const RssiSimulation sim = SimulateRssi(so);
  Result<CalibrationResult> fit = Calibrate(model, sim.observations, {});
  ASSERT_TRUE(fit.ok()) << fit.status().message();
  EXPECT_EQ(fit->values.value(3, S::kExponent), 3.0);
  EXPECT_EQ(fit->values.status(3, S::kExponent), ParameterStatus::kFixed);
  EXPECT_LT(fit->statistics.rms_residual, 1e-8);
}

// A model that wrongly declares η as invisible: the core's check must fail.
class WrongGaugeRssi : public RssiModel {
 public:
  WrongGaugeRssi() : RssiModel({}) {}
  std::vector<GaugeDirection> declared_gauge() const override {
    return {{"tx_power + c, rx_gain - c", {1, -1, 0}},
            {"exponent + c, rx_gain + c", {0, 1, 1}}};
  }
};

TEST(RssiModel, TheDeclaredGaugeIsVerifiedNumerically) {
  const RssiSimulation sim = SimulateRssi({});
  Result<CalibrationResult> fit =
      Calibrate(WrongGaugeRssi(), sim.observations, {});
  ASSERT_FALSE(fit.ok());
  EXPECT_EQ(fit.status().code(), StatusCode::kNumerical);
  EXPECT_THAT(fit.status().message(),
              HasSubstr("declares a gauge direction that changes"));
}

TEST(RssiModel, TwoRoomsWithAGlobalExponentKeepTwoGauges) {
  RssiSimulationOptions so;
  so.shadowing_db = 0;
  so.devices = 8;
  const RssiSimulation a = SimulateRssi(so);
  so.seed = 2;
  const RssiSimulation b = SimulateRssi(so);
  PairObservations obs = a.observations;
  for (int d = 0; d < 8; ++d) obs.devices.Intern("m" + std::to_string(d));
  const PairObservations& ob = b.observations;
  for (int64_t i = 0; i < ob.size(); ++i) {
    obs.source.push_back(ob.source[i] + 8);
    obs.target.push_back(ob.target[i] + 8);
    obs.value.push_back(ob.value[i]);
    obs.reference.push_back(ob.reference[i]);
    obs.input_row.push_back(obs.size() - 1);
  }
  Result<CalibrationResult> fit = Calibrate(Global(), obs, {});
  ASSERT_TRUE(fit.ok()) << fit.status().message();
  EXPECT_EQ(fit->gauge.size(), 2u);
  EXPECT_EQ(fit->statistics.unknowns, 16 * 2 + 1 - 2);
  EXPECT_NEAR(fit->values.value(12, S::kExponent), 2.0, 1e-9);
}

TEST(RssiModel, EveryMethodRunsAndJointIsBest) {
  RssiSimulationOptions so;
  so.shadowing_db = 1.0;
  so.seed = 3;
  const RssiSimulation sim = SimulateRssi(so);
  // Iterative sees each receiver at one distance: η per receiver is held at
  // its default there.
  const RssiModel per = PerReceiver();
  ComparisonOptions co;
  Result<std::vector<MethodComparison>> rows =
      CompareMethods(per, sim.observations, co);
  ASSERT_TRUE(rows.ok()) << rows.status().message();
  ASSERT_EQ(rows->size(), 5u);
  for (const MethodComparison& r : *rows) {
    EXPECT_TRUE(r.ok) << ToString(r.method) << ": " << r.message;
    EXPECT_EQ(r.failed_folds, 0) << ToString(r.method);
  }
  const double none = (*rows)[0].train.avg_rel_error;
  const double joint = (*rows)[4].train.avg_rel_error;
  EXPECT_LT(joint, 0.5 * none);
  EXPECT_LT(joint, (*rows)[1].train.avg_rel_error);  // uniform
  EXPECT_LT(joint, (*rows)[3].train.avg_rel_error);  // mean
  // With a global η, iterative's first stage sees every receiver at one
  // distance: η is held at its default (noted) and the result is that of
  // η fixed at 2.
  CalibrationOptions it;
  it.method = Method::kIterative;
  Result<CalibrationResult> g = Calibrate(Global(), sim.observations, it);
  ASSERT_TRUE(g.ok()) << g.status().message();
  RssiOptions fixed_options;
  fixed_options.exponent = ExponentMode::kFixed;
  Result<CalibrationResult> f =
      Calibrate(RssiModel(fixed_options), sim.observations, it);
  ASSERT_TRUE(f.ok()) << f.status().message();
  for (int d = 0; d < so.devices; ++d) {
    EXPECT_EQ(g->values.value(d, S::kExponent), 2.0);
    EXPECT_EQ(g->values.status(d, S::kExponent), ParameterStatus::kHeld);
    for (int s : {S::kTxPower, S::kRxGain}) {
      EXPECT_NEAR(g->values.value(d, s), f->values.value(d, s), 1e-9);
    }
  }
  EXPECT_THAT(::testing::PrintToString(g->notes),
              HasSubstr("cannot separate exponent[all devices]"));
  for (Method m : {Method::kUniform, Method::kMean, Method::kJoint}) {
    it.method = m;
    EXPECT_TRUE(Calibrate(Global(), sim.observations, it).ok()) << ToString(m);
  }
}

TEST(RssiModel, RssOutputGivesTheSameFitAndPredictsTheReading) {
  RssiSimulationOptions so;
  so.shadowing_db = 1.5;
  const RssiSimulation sim = SimulateRssi(so);
  Result<std::unique_ptr<Model>> rss = RssiModel::Create({{"output", "rss"}});
  ASSERT_TRUE(rss.ok()) << rss.status().message();
  EXPECT_EQ((*rss)->calibrated_unit(), "dBm");
  EXPECT_EQ((*rss)->columns().value, "truth");
  EXPECT_EQ((*rss)->columns().reference, "measured");
  PairObservations swapped = sim.observations;
  std::swap(swapped.value, swapped.reference);
  Result<CalibrationResult> a = Calibrate(Global(), sim.observations, {});
  Result<CalibrationResult> b = Calibrate(**rss, swapped, {});
  ASSERT_TRUE(a.ok() && b.ok());
  for (int d = 0; d < so.devices; ++d) {
    for (int s = 0; s < 3; ++s) {
      EXPECT_NEAR(a->values.value(d, s), b->values.value(d, s), 1e-9);
    }
  }
  const std::vector<double> predicted = (*rss)->Calibrate(swapped, b->values);
  for (int64_t i = 0; i < swapped.size(); ++i) {
    EXPECT_NEAR(predicted[i] - swapped.reference[i], b->residual[i], 1e-9);
  }
}

TEST(RssiModel, ColumnsAndDirection) {
  const PairColumns c = Global().columns();
  EXPECT_EQ(c.source, "transmitter");
  EXPECT_EQ(c.target, "receiver");
  EXPECT_EQ(c.value, "measured");
  EXPECT_EQ(c.reference, "truth");
  EXPECT_TRUE(c.reference_must_be_positive);
  Result<std::unique_ptr<Model>> m = RssiModel::Create(
      {{"swap_direction", true}, {"value_column", "median_dbm"}});
  ASSERT_TRUE(m.ok()) << m.status().message();
  EXPECT_EQ((*m)->columns().source, "receiver");
  EXPECT_EQ((*m)->columns().target, "transmitter");
  EXPECT_EQ((*m)->columns().value, "median_dbm");
}

TEST(RssiModel, BadOptionsAreClearErrors) {
  for (const nlohmann::json& j :
       {nlohmann::json{{"exponent", "per_device"}},
        nlohmann::json{{"exponent_default", -1}},
        nlohmann::json{{"channel", 27}}, nlohmann::json{{"channel", 11.5}},
        nlohmann::json{{"frequency", 2400}, {"channel", 11}},
        nlohmann::json{{"output", "dbm"}}, nlohmann::json{{"unit", "cm"}},
        nlohmann::json{{"swap_direction", 1}}}) {
    Result<std::unique_ptr<Model>> m = RssiModel::Create(j);
    ASSERT_FALSE(m.ok()) << j.dump();
    EXPECT_EQ(m.status().code(), StatusCode::kInvalidArgument);
    EXPECT_THAT(m.status().message(), HasSubstr("rssi model"));
  }
}

TEST(RssiModel, NonPositiveOrMissingDistanceIsAnError) {
  // Through the CSV reader: file, line and column.
  Result<CsvTable> table = CsvTable::Parse(
      "transmitter,receiver,measured,truth\na,b,-60,2\nb,a,-61,0\n", "x.csv");
  ASSERT_TRUE(table.ok());
  Result<PairObservations> obs =
      ReadPairObservations(*table, Global().columns(), {});
  ASSERT_FALSE(obs.ok());
  EXPECT_THAT(obs.status().message(), HasSubstr("x.csv:3:4 (truth)"));
  EXPECT_THAT(obs.status().message(), HasSubstr("must be > 0"));
  // Through the library: the model names the observation.
  PairObservations bad;
  bad.devices.Intern("a");
  bad.devices.Intern("b");
  bad.source = {0, 1};
  bad.target = {1, 0};
  bad.value = {-60, -61};
  bad.reference = {2.0, -1.0};
  bad.input_row = {0, 1};
  Result<CalibrationResult> fit = Calibrate(Global(), bad, {});
  ASSERT_FALSE(fit.ok());
  EXPECT_EQ(fit.status().code(), StatusCode::kInvalidInput);
  EXPECT_THAT(fit.status().message(), HasSubstr("observation 2"));
  // No truth at all: fitting says what it needs.
  bad.reference.clear();
  fit = Calibrate(Global(), bad, {});
  ASSERT_FALSE(fit.ok());
  EXPECT_THAT(fit.status().message(), HasSubstr("true distance"));
  EXPECT_THAT(fit.status().message(), HasSubstr("'truth'"));
}

}  // namespace
}  // namespace macrocal::ranging
