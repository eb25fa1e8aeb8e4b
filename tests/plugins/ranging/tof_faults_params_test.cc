// `macrocal faults --params FILE` on TOF networks: readings tested against
// a calibration that `fit` wrote, without refitting. Fresh readings of the
// same network are clean; a range longer by 10 σ is flagged on its line; a
// file of another model, a device the file lacks and flags that would
// refit are errors with a clear message.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <string>

#include "testing/cli_fixture.h"

namespace macrocal {
namespace {

using ::testing::HasSubstr;

constexpr double kSigma = 0.05;  // m

// 9 devices on a 3 × 3 grid (10 m), every directed pair; measured =
// (d − 0.3) / 0.98 + N(0, σ), weight 1/σ²; `shift` added to data row
// `shifted` (0-based); devices named `prefix` + number.
std::string Network(uint64_t seed, int shifted = -1, double shift = 0,
                    const std::string& prefix = "n") {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0, kSigma);
  std::ostringstream csv;
  csv.precision(10);
  csv << "transmitter,receiver,measured,truth,weight\n";
  int row = 0;
  for (int t = 0; t < 9; ++t) {
    for (int r = 0; r < 9; ++r) {
      if (t == r) continue;
      const double d = 10 * std::hypot(t % 3 - r % 3, t / 3 - r / 3);
      const double e = noise(rng) + (row == shifted ? shift : 0);
      csv << prefix << t << "," << prefix << r << "," << (d - 0.3) / 0.98 + e
          << "," << d << "," << 1 / (kSigma * kSigma) << "\n";
      ++row;
    }
  }
  return csv.str();
}

class TofFaultsParams : public testing::CliFixture {
 protected:
  // The calibration of a clean network: 10 readings per pair, so that its
  // own uncertainty, which the tests leave out, inflates the variance of a
  // new reading's residual by only ≈ 1 + 36 unknowns / 720 readings.
  std::string Calibration() {
    std::string many = Network(1);
    for (int k = 2; k <= 10; ++k) {
      const std::string more = Network(100 + k);
      many += more.substr(more.find('\n') + 1);
    }
    const std::string data = Write("calibration.csv", many);
    EXPECT_EQ(Run("fit " + data + " -o " + Path("params.json")).exit_code, 0);
    return Path("params.json");
  }
};

TEST_F(TofFaultsParams, FreshReadingsAreCleanAndAShiftedRangeIsFlagged) {
  const std::string params = Calibration();
  const std::string clean = Write("clean.csv", Network(3));
  testing::RunResult r =
      Run("faults --params " + params + " --format json " + clean);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_TRUE(j["global"]["passed"].get<bool>()) << r.out;
  EXPECT_EQ(j["global"]["dof"], 72);  // every reading, nothing fitted
  EXPECT_TRUE(j["flagged_observations"].empty()) << r.out;
  EXPECT_TRUE(j["flagged_devices"].empty()) << r.out;
  EXPECT_EQ(j["rounds"].size(), 1u);
  EXPECT_THAT(j["calibration"].get<std::string>(), HasSubstr("params.json"));
  EXPECT_THAT(j["global"]["sigma_source"].get<std::string>(),
              HasSubstr("noise_scale"));
  // Data row 30 (line 32) longer by 10 σ.
  const std::string shifted = Write("shifted.csv", Network(3, 30, 10 * kSigma));
  r = Run("faults --params " + params + " --format json " + shifted);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["flagged_observations"].size(), 1u) << r.out;
  const nlohmann::json& o = j["flagged_observations"][0];
  EXPECT_EQ(o["line"], 32);
  EXPECT_EQ(o["redundancy"], 1.0);
  EXPECT_NEAR(o["standardised_residual"].get<double>(), 10, 2.5);
  // σ = 1 from the weights gives the same answer; the text names the file.
  r = Run("faults --params " + params + " --sigma-from-weights " + shifted);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("tested against the calibration in"));
  EXPECT_THAT(r.out, HasSubstr("flagged observations: 1"));
  EXPECT_THAT(r.out, HasSubstr("a priori"));
}

TEST_F(TofFaultsParams, AnotherModelMissingDevicesAndRefitFlagsAreErrors) {
  const std::string params = Calibration();
  const std::string data = Write("data.csv", Network(3));
  testing::RunResult r =
      Run("faults --model rssi --params " + params + " " + data);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_THAT(r.err, HasSubstr("calibration of model 'tof', not 'rssi'"));
  r = Run("faults --params " + params + " " +
          Write("other.csv", Network(3, -1, 0, "m")));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_THAT(r.err, HasSubstr("no calibration for 9 device(s)"));
  r = Run("faults --params " + params + " --max-rounds 3 " + data);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_THAT(r.err, HasSubstr("do not apply"));
  r = Run("faults --params " + params +
          " --sigma-from-data --sigma-from-weights " + data);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_THAT(r.err, HasSubstr("exclude each other"));
  r = Run("faults --params " + params + " --tie-tx-rx " + data);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_THAT(r.err, HasSubstr("tie_tx_rx"));
  r = Run("faults --sigma-from-data " + data);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_THAT(r.err, HasSubstr("goes with --params"));
}

}  // namespace
}  // namespace macrocal
