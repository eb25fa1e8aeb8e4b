// Weak corners and implausible values through the TOF model: a part of the
// network the observations cannot determine does not stop the fit, its
// parameters are unidentified and named, the rest equals the fit without it;
// strict fits fail as before; gains of the wrong sign are counted and named.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include "macrocal/calibration.h"
#include "ranging/tof_model.h"
#include "ranging/tof_simulator.h"
#include "testing/pair_rows.h"

namespace macrocal::ranging {
namespace {

using macrocal::testing::PairRow;
using macrocal::testing::Rows;
using ::testing::HasSubstr;
using Slot = TofModel::Slot;

std::vector<PairRow> TestbedRows(uint64_t seed) {
  SimulationOptions so;
  so.seed = seed;
  Result<Simulation> sim = SimulateTof(so);
  EXPECT_TRUE(sim.ok());
  const PairObservations obs = SimulationToObservations(*sim);
  std::vector<PairRow> rows;
  for (int64_t i = 0; i < obs.size(); ++i) {
    rows.emplace_back(obs.devices.name(obs.source[i]),
                      obs.devices.name(obs.target[i]), obs.value[i],
                      obs.reference[i]);
  }
  return rows;
}

// "a" sees only "b"; "b" sees only "a" and one device of the network.
std::vector<PairRow> WithWeakCorner(std::vector<PairRow> rows) {
  const std::string n = std::get<0>(rows.front());
  rows.emplace_back("a", "b", 95.5, 60.0);
  rows.emplace_back("b", "a", 97.25, 60.0);
  rows.emplace_back("b", n, 70.125, 45.0);
  rows.emplace_back(n, "b", 71.5, 45.0);
  return rows;
}

std::string AllNotes(const CalibrationResult& r) {
  std::string all;
  for (const std::string& n : r.notes) all += n + "\n";
  return all;
}

void ExpectSameValuesOffTheCorner(const PairObservations& with,
                                  const CalibrationResult& a,
                                  const PairObservations& without,
                                  const CalibrationResult& b) {
  for (int32_t d = 0; d < without.devices.size(); ++d) {
    const int32_t e = with.devices.Find(without.devices.name(d));
    ASSERT_GE(e, 0);
    for (int s = 0; s < 4; ++s) {
      EXPECT_EQ(a.values.status(e, s), b.values.status(d, s));
      const double v = b.values.value(d, s);
      EXPECT_NEAR(a.values.value(e, s), v, 1e-9 * (1 + std::abs(v)))
          << without.devices.name(d) << " slot " << s;
    }
  }
}

TEST(TofWeakCorners, TheRestFitsAsWithoutTheCornerWhoseParametersAreNamed) {
  const TofModel model({"cm"});
  const std::vector<PairRow> base = TestbedRows(4);
  const PairObservations without = Rows(base);
  const PairObservations with = Rows(WithWeakCorner(base));
  for (GaugePolicy gauge : {GaugePolicy::kSumToZero, GaugePolicy::kReference}) {
    CalibrationOptions o;
    o.gauge = gauge;
    o.reference = std::get<1>(base.front());
    Result<CalibrationResult> a = Calibrate(model, with, o);
    ASSERT_TRUE(a.ok()) << a.status().message();
    Result<CalibrationResult> b = Calibrate(model, without, o);
    ASSERT_TRUE(b.ok()) << b.status().message();
    ExpectSameValuesOffTheCorner(with, *a, without, *b);
    ASSERT_EQ(a->unidentified_parts.size(), 1u);
    const UnidentifiedPart& part = a->unidentified_parts[0];
    EXPECT_EQ(part.devices, (std::vector<std::string>{"a", "b"}));
    EXPECT_EQ(part.observations, 4);
    EXPECT_GE(part.invisible_directions, 1);
    ASSERT_FALSE(part.directions.empty());
    EXPECT_THAT(part.directions[0],
                HasSubstr("together leaves every prediction unchanged"));
    // Exactly the named parameters are unidentified, none has a σ.
    std::set<std::string> named(part.parameters.begin(), part.parameters.end());
    EXPECT_EQ(named.size(), part.parameters.size());
    int64_t unidentified = 0;
    for (int32_t d = 0; d < with.devices.size(); ++d) {
      for (int s = 0; s < 4; ++s) {
        const std::string name =
            model.parameters()[s].name + "[" + with.devices.name(d) + "]";
        const bool is_unidentified =
            a->values.status(d, s) == ParameterStatus::kUnidentified;
        EXPECT_EQ(is_unidentified, named.count(name) == 1) << name;
        unidentified += is_unidentified;
        if (is_unidentified && a->uncertainty.available) {
          EXPECT_TRUE(std::isnan(a->uncertainty.Sigma(d, s))) << name;
        }
      }
    }
    EXPECT_GT(unidentified, 0);
    ASSERT_EQ(a->gauge.size(), 1u);
    EXPECT_EQ(a->gauge[0].unidentified, unidentified);
    EXPECT_THAT(AllNotes(*a), HasSubstr("weak corner"));
    EXPECT_THAT(AllNotes(*a), HasSubstr("(a, b)"));
    // The calibration function gives no value where it needs them.
    const std::vector<double> cal = model.Calibrate(with, a->values);
    for (int64_t i = 0; i < with.size(); ++i) {
      const bool corner = with.devices.name(with.source[i]) == "b" ||
                          with.devices.name(with.target[i]) == "b";
      EXPECT_EQ(std::isnan(cal[i]), corner) << "row " << i;
    }
  }
}

// The iterative solver cannot see the corner in pivots: its rank check (a
// second solve from another start) finds it, and the stage is solved again
// with the direct solver, so the answer is the direct one.
TEST(TofWeakCorners, TheIterativeSolverFindsTheCornerAndDefersToTheDirect) {
  const TofModel model({"cm"});
  const PairObservations with = Rows(WithWeakCorner(TestbedRows(4)));
  CalibrationOptions direct;
  direct.solver = LinearSolver::kDirect;
  CalibrationOptions iterative;
  iterative.solver = LinearSolver::kIterative;
  Result<CalibrationResult> a = Calibrate(model, with, direct);
  Result<CalibrationResult> b = Calibrate(model, with, iterative);
  ASSERT_TRUE(a.ok()) << a.status().message();
  ASSERT_TRUE(b.ok()) << b.status().message();
  ASSERT_EQ(b->unidentified_parts.size(), 1u);
  EXPECT_EQ(b->unidentified_parts[0].parameters,
            a->unidentified_parts[0].parameters);
  EXPECT_THAT(AllNotes(*b), HasSubstr("rank check found"));
  for (int32_t d = 0; d < with.devices.size(); ++d) {
    for (int s = 0; s < 4; ++s) {
      EXPECT_EQ(a->values.status(d, s), b->values.status(d, s));
      if (a->values.status(d, s) == ParameterStatus::kEstimated) {
        EXPECT_NEAR(a->values.value(d, s), b->values.value(d, s), 1e-9);
      }
    }
  }
}

TEST(TofWeakCorners, StrictFailsWithTheOldMessage) {
  const TofModel model({"cm"});
  CalibrationOptions o;
  o.strict = true;
  Result<CalibrationResult> r =
      Calibrate(model, Rows(WithWeakCorner(TestbedRows(4))), o);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kUnidentifiable);
  EXPECT_THAT(r.status().message(),
              HasSubstr("beyond the model's declared gauge"));
  EXPECT_FALSE(r.status().devices().empty());
}

TEST(TofWeakCorners, ABipartiteNetworkFitsWithEverythingUnidentified) {
  std::vector<PairRow> rows;
  for (std::string x : {"a", "b"}) {
    for (std::string y : {"c", "d"}) {
      rows.emplace_back(x, y, 12.0, 10.0);
      rows.emplace_back(y, x, 12.5, 10.0);
    }
  }
  const TofModel model({"m", /*tie_tx_rx=*/true, /*fixed_gain=*/true});
  Result<CalibrationResult> r = Calibrate(model, Rows(rows), {});
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_EQ(r->unidentified_parts.size(), 1u);
  EXPECT_EQ(r->unidentified_parts[0].devices.size(), 4u);
  for (int32_t d = 0; d < 4; ++d) {
    EXPECT_EQ(r->values.status(d, Slot::kTxBias),
              ParameterStatus::kUnidentified);
  }
}

TEST(TofImplausible, AReversedTransmitterGetsANegativeGainNamedInANote) {
  const TofModel model({"cm"});
  std::vector<PairRow> rows = TestbedRows(5);
  // One transmitter whose readings fall as the distance grows.
  const std::string bad = std::get<0>(rows.front());
  for (PairRow& row : rows) {
    if (std::get<0>(row) == bad) std::get<2>(row) = 400.0 - std::get<2>(row);
  }
  Result<CalibrationResult> r = Calibrate(model, Rows(rows), {});
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_FALSE(r->implausible.empty());
  const ImplausibleValues& e = r->implausible[0];
  EXPECT_EQ(e.kind, "outside");
  EXPECT_EQ(e.parameter, "tx_gain");
  EXPECT_EQ(e.range, "> 0");
  EXPECT_EQ(e.count, 1);
  ASSERT_EQ(e.devices.size(), 1u);
  EXPECT_EQ(e.devices[0], bad);
  EXPECT_LT(e.worst[0], 0);
  EXPECT_THAT(AllNotes(*r), HasSubstr("implausible values: 1 of"));
  EXPECT_THAT(AllNotes(*r), HasSubstr("--prior '*:tx_gain=MEAN,SIGMA'"));
}

TEST(TofImplausible, AHealthyNetworkGetsNoNote) {
  const TofModel model({"cm"});
  Result<CalibrationResult> r = Calibrate(model, Rows(TestbedRows(5)), {});
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r->implausible.empty());
  EXPECT_THAT(AllNotes(*r), ::testing::Not(HasSubstr("implausible values")));
}

}  // namespace
}  // namespace macrocal::ranging
