// Every kind of fault the temperature simulator injects is found by
// `faults`: noise, a stuck sensor, a step, NLOS-like hot readings are also
// named; a drift is found. Offset and gain errors are calibration.
#include <gtest/gtest.h>

#include "testing/simulated_faults.h"

namespace macrocal {
namespace {

using testing::FlaggedKind;
using testing::SimulateAndDetect;

TEST(TemperatureFaultInjection, EveryKindIsFound) {
  struct Case {
    const char* kind;
    double size;
    const char* reported;  // "" = any kind
  } cases[] = {{"noise", 5, "noise"},
               {"stuck", 5, "stuck"},
               {"step", 5, "step"},
               {"nlos", 5, "outliers"},
               {"drift", 10, ""}};
  for (const Case& c : cases) {
    Result<testing::SimulatedFaults> r =
        SimulateAndDetect("temperature", {{"seed", 2}},
                          {{"fault", c.kind}, {"fault_size", c.size}},
                          "temperature", nlohmann::json::object());
    ASSERT_TRUE(r.ok()) << r.status().message();
    const std::string bad = r->simulated.truth["injected_faults"]["devices"][0];
    const std::string kind = FlaggedKind(r->report, bad);
    EXPECT_FALSE(kind.empty()) << c.kind << "\n" << FaultReportText(r->report);
    if (*c.reported) {
      EXPECT_EQ(kind, c.reported) << c.kind;
    }
    EXPECT_EQ(r->report.flagged_devices.size(), 1u)
        << c.kind << "\n"
        << FaultReportText(r->report);
  }
}

TEST(TemperatureFaultInjection, OffsetAndGainErrorsAreCalibration) {
  for (const char* kind : {"bias", "gain"}) {
    Result<testing::SimulatedFaults> r = SimulateAndDetect(
        "temperature", {{"seed", 4}}, {{"fault", kind}, {"fault_size", 20.0}},
        "temperature", nlohmann::json::object());
    ASSERT_TRUE(r.ok()) << r.status().message();
    EXPECT_TRUE(r->report.flagged_devices.empty())
        << kind << "\n"
        << FaultReportText(r->report);
  }
}

}  // namespace
}  // namespace macrocal
