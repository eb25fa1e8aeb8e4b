// Every kind of fault the clock simulator injects is found by `faults`, and
// named: noise, a step, a drift (a change of rate from some time on),
// NLOS-like late receptions, a stuck clock. A constant offset is what the
// model estimates, not a fault.
#include <gtest/gtest.h>

#include "testing/simulated_faults.h"

namespace macrocal {
namespace {

using testing::FlaggedKind;
using testing::SimulateAndDetect;

TEST(ClockFaultInjection, EveryKindIsFoundAndNamed) {
  struct Case {
    const char* kind;
    double size;
    const char* reported;
  } cases[] = {{"noise", 5, "noise"},
               {"step", 5, "step"},
               {"drift", 10, "drift"},
               {"nlos", 5, "outliers"},
               {"stuck", 5, "stuck"}};
  for (const Case& c : cases) {
    Result<testing::SimulatedFaults> r = SimulateAndDetect(
        "clock", {{"seed", 2}}, {{"fault", c.kind}, {"fault_size", c.size}},
        "clock", nlohmann::json::object());
    ASSERT_TRUE(r.ok()) << r.status().message();
    const std::string bad = r->simulated.truth["injected_faults"]["devices"][0];
    EXPECT_EQ(FlaggedKind(r->report, bad), c.reported)
        << c.kind << "\n"
        << FaultReportText(r->report);
    EXPECT_EQ(r->report.flagged_devices.size(), 1u)
        << c.kind << "\n"
        << FaultReportText(r->report);
  }
}

TEST(ClockFaultInjection, AStepIsSizedInNanoseconds) {
  // 8 σ of 50 ns jitter: a 400 ns step, of which the clock's own offset
  // and skew absorb a part.
  Result<testing::SimulatedFaults> r = SimulateAndDetect(
      "clock", {{"seed", 2}}, {{"fault", "step"}, {"fault_size", 8.0}}, "clock",
      nlohmann::json::object());
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_EQ(r->report.flagged_devices.size(), 1u);
  EXPECT_EQ(r->report.flagged_devices[0].kind, "step");
  EXPECT_GT(r->report.flagged_devices[0].effect, 250);
  EXPECT_LT(r->report.flagged_devices[0].effect, 450);
}

TEST(ClockFaultInjection, AnOffsetIsNotAFault) {
  Result<testing::SimulatedFaults> r = SimulateAndDetect(
      "clock", {{"seed", 3}}, {{"fault", "bias"}, {"fault_size", 50.0}},
      "clock", nlohmann::json::object());
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_TRUE(r->report.flagged_devices.empty()) << FaultReportText(r->report);
}

}  // namespace
}  // namespace macrocal
