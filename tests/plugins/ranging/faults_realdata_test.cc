// Real data, readings tested against a calibration fitted before
// (TestAgainstCalibration, docs/faults.md): DW1000 ranges behind a metal
// plate and a water container against the clear line-of-sight fit
// (../shared/data/uwb-dw1000-los-nlos, A. Kasdorf 2018), and RSS links
// with people walking against the empty-room fit of the Utah office
// (../shared/data/rss-utah-office, Bocca et al. 2013). Asserts what
// benchmarks/faults_uwb_nlos.py and faults_utah.py measured, with margin.
// Skipped when the data are absent.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include "builtin/builtin_plugins.h"
#include "macrocal/faults.h"
#include "macrocal/fit_report.h"
#include "macrocal/fit_request.h"

namespace macrocal {
namespace {

const std::string kData = MACROCAL_SHARED_DATA;

class FaultsRealData : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("macrocal_faults_realdata_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string Write(const std::string& name, const std::string& text) {
    const std::string path = (dir_ / name).string();
    std::ofstream(path) << text;
    return path;
  }
  // `fit` of `input` (model options as on the command line), its parameter
  // file written.
  std::string Calibrate(const std::string& input, const std::string& model,
                        const nlohmann::json& options) {
    FitRequest request;
    request.model = model;
    request.model_options = options;
    request.input = input;
    Result<FitOutcome> fit = Fit(BuiltinRegistry(), request);
    EXPECT_TRUE(fit.ok()) << fit.status().message();
    if (!fit.ok()) return "";
    return Write("params.json", FitParametersJson(*fit).dump());
  }
  Result<FaultReport> Test(const std::string& params,
                           const std::string& input) {
    CalibrationTestRequest request;
    request.params = params;
    request.input = input;
    return TestAgainstCalibration(BuiltinRegistry(), request, {});
  }
  std::filesystem::path dir_;
};

// The lines of a CSV file, header first.
std::vector<std::string> Lines(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

// Field `k` (0-based) of a CSV line without quotes.
std::string Field(const std::string& line, int k) {
  std::stringstream s(line);
  std::string f;
  for (int i = 0; i <= k; ++i) std::getline(s, f, ',');
  return f;
}

struct PerDistance {
  int readings = 0, flagged = 0;
  double sum_residual = 0;
  double fraction() const { return static_cast<double>(flagged) / readings; }
  double mean() const { return sum_residual / readings; }
};

// Per truth distance (column 3 of the UWB files): readings flagged and the
// mean residual against the calibration.
std::map<std::string, PerDistance> ByDistance(const FaultReport& r,
                                              const std::string& path) {
  const std::vector<std::string> lines = Lines(path);
  EXPECT_EQ(static_cast<int64_t>(lines.size()) - 1, r.observations);
  std::map<std::string, PerDistance> by;
  for (int64_t i = 0; i < r.observations; ++i) {
    PerDistance& d = by[Field(lines[i + 1], 3)];
    ++d.readings;
    d.flagged += std::abs(r.standardised_residual[i]) > r.reading_threshold;
    d.sum_residual += r.residual[i];
  }
  return by;
}

TEST_F(FaultsRealData, UwbRangesBehindObstaclesStandOutAgainstTheLosFit) {
  const std::string dir = kData + "/uwb-dw1000-los-nlos";
  if (!std::filesystem::exists(dir + "/los.csv")) {
    GTEST_SKIP() << dir << " not found";
  }
  const std::string params =
      Calibrate(dir + "/los.csv", "tof", nlohmann::json::object());
  for (const char* name : {"nlos_metal", "nlos_water"}) {
    const std::string path = dir + "/" + name + ".csv";
    Result<FaultReport> r = Test(params, path);
    ASSERT_TRUE(r.ok()) << r.status().message();
    EXPECT_FALSE(r->initial.passed) << name;
    const double sigma = r->initial.sigma;
    EXPECT_GT(sigma, 0.02) << name;  // the LOS fit's noise scale, m
    EXPECT_LT(sigma, 0.04) << name;
    int far = 0, near = 0, far_flagged = 0, near_flagged = 0;
    for (const auto& [truth, d] : ByDistance(*r, path)) {
      // Distances where the obstacle moves the mean range by more than 7 σ
      // (the threshold |w| > 4.86 plus a margin: NLOS ranges spread widely,
      // MAD up to 0.48 m at 8.5 m behind the plate): most of their ranges
      // are flagged (measured: 52-100 %); within 2 σ, few are (0-0.6 %).
      if (std::abs(d.mean()) > 7 * sigma) {
        ++far;
        far_flagged += d.fraction() > 0.45;
      } else if (std::abs(d.mean()) < 2 * sigma) {
        ++near;
        near_flagged += d.fraction() > 0.05;
      }
    }
    // Measured: 2 distances behind the plate (8.5, 9.0 m), 12 behind the
    // water.
    EXPECT_GE(far, std::string(name) == "nlos_water" ? 11 : 2) << name;
    EXPECT_EQ(far_flagged, far) << name;
    EXPECT_EQ(near_flagged, 0) << name;
  }
}

TEST_F(FaultsRealData, UwbLosRangesTheFitDidNotSeeAreRarelyFlagged) {
  const std::string los = kData + "/uwb-dw1000-los-nlos/los.csv";
  if (!std::filesystem::exists(los)) GTEST_SKIP() << los << " not found";
  // Fitted on the first 250 ranges of every distance, tested on the last;
  // and fitted on 1.0, 2.0, ..., 9.0 m, tested on 1.5, 2.5, ..., 8.5 m.
  // Measured: none flagged of 4250 and of 4000.
  const std::vector<std::string> lines = Lines(los);
  std::string first = lines[0] + "\n", last = first, whole = first,
              half = first;
  std::map<std::string, int> seen;
  for (size_t k = 1; k < lines.size(); ++k) {
    const std::string truth = Field(lines[k], 3);
    (++seen[truth] <= 250 ? first : last) += lines[k] + "\n";
    const double metres = std::stod(truth);
    (metres == std::floor(metres) ? whole : half) += lines[k] + "\n";
  }
  for (const auto& [train, held, count] :
       {std::tuple{first, last, 4250}, std::tuple{whole, half, 4000}}) {
    const std::string params =
        Calibrate(Write("train.csv", train), "tof", nlohmann::json::object());
    Result<FaultReport> r = Test(params, Write("held.csv", held));
    ASSERT_TRUE(r.ok()) << r.status().message();
    EXPECT_EQ(r->observations, count);
    EXPECT_LT(r->flagged_observations.size(), 5u) << count;
  }
}

// The rows of one phase and channel of links.csv (header kept), as the
// docs' awk filter selects them.
std::string UtahRows(const std::string& path, const std::string& phase,
                     int channel) {
  const std::vector<std::string> lines = Lines(path);
  std::string text = lines[0] + "\n";
  for (size_t k = 1; k < lines.size(); ++k) {
    if (Field(lines[k], 1) == phase &&
        Field(lines[k], 2) == std::to_string(channel)) {
      text += lines[k] + "\n";
    }
  }
  return text;
}

TEST_F(FaultsRealData, UtahWalkersDoNotStandOutAgainstTheEmptyRoomFit) {
  // What the test can say here: the log-distance calibration leaves 6 dB of
  // static multipath scatter per link, and people walking move a link's
  // mean RSS by 1 dB (sd of test − calibration): no test link is flagged
  // (measured: 0 of 2976 on channel 11), and the residuals of the test
  // phase are smaller than the empty room's (5.59 against 6.05 dB RMS).
  const std::string path = kData + "/rss-utah-office/links.csv";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " not found";
  const nlohmann::json options = {{"channel", 11}, {"tx_power", 4.5}};
  const std::string calibration =
      Write("cal.csv", UtahRows(path, "calibration", 11));
  const std::string params = Calibrate(calibration, "rssi", options);
  Result<FaultReport> cal = Test(params, calibration);
  Result<FaultReport> test =
      Test(params, Write("test.csv", UtahRows(path, "test", 11)));
  ASSERT_TRUE(cal.ok()) << cal.status().message();
  ASSERT_TRUE(test.ok()) << test.status().message();
  EXPECT_EQ(test->observations, 2976);
  EXPECT_GT(test->initial.sigma, 5.5);  // dB
  EXPECT_LT(test->initial.sigma, 6.5);
  EXPECT_LE(cal->flagged_observations.size(), 5u);
  EXPECT_LE(test->flagged_observations.size(), 5u);
  auto rms = [](const FaultReport& r) {
    return r.initial.sigma *
           std::sqrt(r.initial.chi2 / static_cast<double>(r.initial.dof));
  };
  EXPECT_LT(rms(*test), rms(*cal) - 0.2);
}

}  // namespace
}  // namespace macrocal
