// Fault detection on TOF ranging networks: a clean network passes, a noisy
// transmitter and NLOS-like positive errors on one receiver's ranges are
// found and named with their kind; the command line writes the JSON keys a
// reader relies on.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <string>

#include "builtin/builtin_plugins.h"
#include "macrocal/faults.h"

namespace macrocal {
namespace {

using ::testing::Contains;
using ::testing::Field;
using ::testing::HasSubstr;

constexpr double kSigma = 0.05;  // m

enum class Fault { kNone, kNoisyTransmitter, kNlosReceiver };

// 16 devices on a 4 × 4 grid (10 m), every directed pair; measured =
// (d − 0.3) / 0.98 + N(0, σ), weight 1/σ². Faults on n5 (transmitter) or
// n10 (receiver).
std::string Network(Fault fault, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0, kSigma);
  std::uniform_real_distribution<double> uniform(0, 1);
  std::ostringstream csv;
  csv << "transmitter,receiver,measured,truth,weight\n";
  for (int t = 0; t < 16; ++t) {
    for (int r = 0; r < 16; ++r) {
      if (t == r) continue;
      const double d = 10 * std::hypot(t % 4 - r % 4, t / 4 - r / 4);
      double e = noise(rng);
      if (fault == Fault::kNoisyTransmitter && t == 5) e *= 6;
      if (fault == Fault::kNlosReceiver && r == 10 && uniform(rng) < 0.4) {
        e += 1.0 + uniform(rng);  // 20–40 σ, always longer
      }
      csv << "n" << t << ",n" << r << "," << (d - 0.3) / 0.98 + e << "," << d
          << "," << 1 / (kSigma * kSigma) << "\n";
    }
  }
  return csv.str();
}

class TofFaults : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("macrocal_tof_faults_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  Result<FaultReport> Detect(const std::string& csv) {
    const std::string path = (dir_ / "obs.csv").string();
    std::ofstream(path) << csv;
    FitRequest request;
    request.model = "tof";
    request.input = path;
    request.calibration.weights_are_inverse_variances = true;
    return DetectFaults(BuiltinRegistry(), request, {});
  }
  std::filesystem::path dir_;
};

TEST_F(TofFaults, CleanNetworkPasses) {
  Result<FaultReport> r = Detect(Network(Fault::kNone, 1));
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_TRUE(r->initial.passed) << FaultReportText(*r);
  EXPECT_TRUE(r->flagged_devices.empty()) << FaultReportText(*r);
  EXPECT_TRUE(r->flagged_observations.empty());
  EXPECT_EQ(r->initial.dof, 240 - (4 * 16 - 2));
}

TEST_F(TofFaults, NoisyTransmitterIsFoundAsNoise) {
  Result<FaultReport> r = Detect(Network(Fault::kNoisyTransmitter, 2));
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_FALSE(r->initial.passed);
  ASSERT_FALSE(r->flagged_devices.empty()) << FaultReportText(*r);
  const DeviceTest& d = r->flagged_devices.front();
  EXPECT_EQ(d.id, "n5") << FaultReportText(*r);
  EXPECT_EQ(d.role, "transmitter");
  EXPECT_EQ(d.kind, "noise");
  EXPECT_GT(d.effect, 3 * kSigma);
}

TEST_F(TofFaults, NlosRangesOfOneReceiverAreFlaggedAsOneSidedOutliers) {
  Result<FaultReport> r = Detect(Network(Fault::kNlosReceiver, 3));
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_TRUE(r->final_test.passed) << FaultReportText(*r);
  ASSERT_FALSE(r->flagged_devices.empty()) << FaultReportText(*r);
  EXPECT_EQ(r->flagged_devices.front().id, "n10") << FaultReportText(*r);
  EXPECT_EQ(r->flagged_devices.front().role, "receiver");
  EXPECT_THAT(r->flagged_devices.front().kind, HasSubstr("outliers"))
      << FaultReportText(*r);
  // Every flagged reading is a range to n10, and longer than the truth
  // (negative residual: predicted distance minus truth... the calibrated
  // range is too long, so prediction − truth > 0).
  ASSERT_FALSE(r->flagged_observations.empty());
  for (const ReadingTest& t : r->flagged_observations) {
    ASSERT_EQ(t.devices.size(), 2u);
    EXPECT_EQ(t.devices[1], "n10") << "line " << t.line;
    EXPECT_GT(t.residual, 0) << "line " << t.line;
  }
}

TEST_F(TofFaults, CommandLineJsonHasTheDocumentedKeys) {
  const std::string path = (dir_ / "nlos.csv").string();
  std::ofstream(path) << Network(Fault::kNlosReceiver, 3);
  const std::string out = (dir_ / "faults.json").string();
  const std::string cmd = std::string(MACROCAL_CLI) +
                          " faults --sigma-from-weights --format json -o " +
                          out + " " + path + " 2>/dev/null";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  std::ifstream in(out);
  const nlohmann::json j = nlohmann::json::parse(in);
  for (const char* key : {"chi2", "dof", "p_value"}) {
    EXPECT_TRUE(j["global"].contains(key)) << key;
  }
  EXPECT_TRUE(j["rounds"].is_array());
  ASSERT_FALSE(j["flagged_devices"].empty());
  for (const char* key :
       {"id", "role", "kind", "statistic", "p_value", "effect"}) {
    EXPECT_TRUE(j["flagged_devices"][0].contains(key)) << key;
  }
  ASSERT_FALSE(j["flagged_observations"].empty());
  for (const char* key :
       {"line", "devices", "standardised_residual", "redundancy", "p_value"}) {
    EXPECT_TRUE(j["flagged_observations"][0].contains(key)) << key;
  }
}

}  // namespace
}  // namespace macrocal
