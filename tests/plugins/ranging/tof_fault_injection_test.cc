// Every kind of fault the TOF simulators inject is found by `faults` on the
// Calamari testbed's geometry (eq. (7) with Gaussian noise of 5 cm and
// inverse-variance weights), in the role injected; a transmitter's bias is
// calibration (eq. (7) has a bias per transmitter) and is not flagged.
#include <gtest/gtest.h>

#include "testing/simulated_faults.h"

namespace macrocal {
namespace {

using testing::FlaggedKind;
using testing::SimulateAndDetect;

Result<testing::SimulatedFaults> Calamari(const std::string& kind,
                                          const std::string& role,
                                          uint64_t seed) {
  return SimulateAndDetect(
      "calamari",
      {{"noise_free", true}, {"noise", 5.0}, {"weights", true}, {"seed", seed}},
      {{"fault", kind}, {"fault_role", role}}, "tof", {{"unit", "cm"}},
      /*weights_are_variances=*/true);
}

TEST(TofFaultInjection, EveryKindIsFoundInItsRole) {
  struct Case {
    const char* kind;
    const char* role;
    const char* reported;  // "" = any kind
  } cases[] = {{"noise", "transmitter", "noise"},
               {"noise", "receiver", "noise"},
               {"stuck", "receiver", ""},
               {"nlos", "receiver", ""}};
  for (const Case& c : cases) {
    for (uint64_t seed : {1, 2}) {
      Result<testing::SimulatedFaults> r = Calamari(c.kind, c.role, seed);
      ASSERT_TRUE(r.ok()) << r.status().message();
      const std::string bad =
          r->simulated.truth["injected_faults"]["devices"][0];
      bool found = false;
      for (const DeviceTest& d : r->report.flagged_devices) {
        if (d.id == bad && d.role == c.role) found = true;
        EXPECT_EQ(d.id, bad) << c.kind << " seed " << seed << "\n"
                             << FaultReportText(r->report);
      }
      EXPECT_TRUE(found) << c.kind << " seed " << seed << "\n"
                         << FaultReportText(r->report);
      if (*c.reported) {
        EXPECT_EQ(FlaggedKind(r->report, bad), c.reported) << c.kind;
      }
    }
  }
}

TEST(TofFaultInjection, ABiasTheModelAbsorbsIsNotAFault) {
  Result<testing::SimulatedFaults> r = Calamari("bias", "transmitter", 3);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_TRUE(r->report.flagged_devices.empty()) << FaultReportText(r->report);
}

}  // namespace
}  // namespace macrocal
