// Fault detection on a temperature array: a stuck sensor is found as
// stuck; a clean array passes.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

#include "builtin/builtin_plugins.h"
#include "macrocal/faults.h"

namespace macrocal {
namespace {

// Five co-located sensors, 60 instants of a varying stimulus, noise
// 0.05 °C; sensor s3 stuck at 21.0 °C when `stuck`.
std::string Array(bool stuck, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0, 0.05);
  std::ostringstream csv;
  csv << "event,sensor,value\n";
  for (int e = 0; e < 60; ++e) {
    const double x = 20 + 5 * std::sin(0.2 * e);
    for (int s = 0; s < 5; ++s) {
      const double y =
          stuck && s == 3 ? 21.0 : (x - 0.2 * s) / (1 + 0.02 * s) + noise(rng);
      csv << "t" << e << ",s" << s << "," << y << "\n";
    }
  }
  return csv.str();
}

Result<FaultReport> Detect(const std::string& csv) {
  const std::string path =
      (std::filesystem::temp_directory_path() /
       ("macrocal_temp_faults_" + std::to_string(::getpid()) + ".csv"))
          .string();
  std::ofstream(path) << csv;
  FitRequest request;
  request.model = "temperature";
  request.input = path;
  Result<FaultReport> r = DetectFaults(BuiltinRegistry(), request, {});
  std::filesystem::remove(path);
  return r;
}

TEST(TemperatureFaults, CleanArrayPasses) {
  Result<FaultReport> r = Detect(Array(false, 1));
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_TRUE(r->initial.passed) << FaultReportText(*r);
  EXPECT_TRUE(r->flagged_devices.empty()) << FaultReportText(*r);
}

TEST(TemperatureFaults, StuckSensorIsFoundAsStuck) {
  Result<FaultReport> r = Detect(Array(true, 2));
  ASSERT_TRUE(r.ok()) << r.status().message();
  // The stuck sensor pulls every instant's estimated temperature, so the
  // robust noise scale of the first fit is inflated: it is excluded before
  // any test, and the rest then passes.
  ASSERT_FALSE(r->rounds.empty());
  EXPECT_NE(r->rounds.front().excluded.find("s3 (stuck"), std::string::npos)
      << FaultReportText(*r);
  EXPECT_TRUE(r->final_test.passed) << FaultReportText(*r);
  ASSERT_FALSE(r->flagged_devices.empty()) << FaultReportText(*r);
  EXPECT_EQ(r->flagged_devices.front().id, "s3") << FaultReportText(*r);
  EXPECT_EQ(r->flagged_devices.front().role, "sensor");
  EXPECT_EQ(r->flagged_devices.front().kind, "stuck") << FaultReportText(*r);
}

}  // namespace
}  // namespace macrocal
