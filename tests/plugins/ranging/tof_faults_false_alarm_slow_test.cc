// Monte Carlo (label "slow"; MACROCAL_MC_RUNS networks, 200 by default): on
// clean Calamari-geometry networks that follow eq. (7) plus Gaussian noise
// with inverse-variance weights, a device is flagged in α of them (Šidák
// over the device roles makes α the family-wise rate), and the global test
// alarms at most at α, within binomial sampling error. At most: eq. (7)
// regresses the true distance on the noisy estimate (the error is in the
// regressor), so the fit takes a little more than its parameters' share of
// the noise out of the residuals — mean χ²/dof 0.985 here, not 1
// (docs/faults.md) — and the global test is conservative.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "testing/simulated_faults.h"

namespace macrocal {
namespace {

int Runs() {
  const char* env = std::getenv("MACROCAL_MC_RUNS");
  return env != nullptr && std::atoi(env) > 0 ? std::atoi(env) : 200;
}

TEST(TofFaultsFalseAlarm, CleanNetworksAlarmAtAlpha) {
  const int runs = Runs();
  const double alpha = 0.05;
  FaultOptions options;
  options.alpha = alpha;
  int global = 0, devices = 0;
  double chi2 = 0;
  for (int seed = 1; seed <= runs; ++seed) {
    Result<testing::SimulatedFaults> r = testing::SimulateAndDetect(
        "calamari",
        {{"noise_free", true},
         {"noise", 5.0},
         {"weights", true},
         {"seed", seed}},
        {}, "tof", {{"unit", "cm"}}, /*weights_are_variances=*/true, options);
    ASSERT_TRUE(r.ok()) << r.status().message();
    global += !r->report.initial.passed;
    chi2 += r->report.initial.chi2 / static_cast<double>(r->report.initial.dof);
    devices += !r->report.flagged_devices.empty();
  }
  std::printf(
      "%d clean networks, alpha %g: global test alarmed on %d, a "
      "device flagged on %d; mean chi2/dof %.4f\n",
      runs, alpha, global, devices, chi2 / runs);
  const double sd = std::sqrt(runs * alpha * (1 - alpha));
  // Within 3.5 binomial standard deviations of α·runs.
  EXPECT_NEAR(devices, runs * alpha, 3.5 * sd) << devices << " of " << runs;
  EXPECT_LE(global, runs * alpha + 3.5 * sd) << global << " of " << runs;
  EXPECT_GE(global, runs * alpha / 5) << global << " of " << runs;
  EXPECT_NEAR(chi2 / runs, 0.985, 0.01);
}

}  // namespace
}  // namespace macrocal
