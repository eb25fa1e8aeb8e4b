// Fitting after fault exclusion (FitRequest::exclude_faults) on a TOF
// network with one bad range: the parameter file lists exactly that line,
// the parameters are those of a fit of the file without the row, the file
// reads back, and what fault detection does not take is refused.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "builtin/builtin_plugins.h"
#include "macrocal/faults.h"
#include "macrocal/fit_report.h"
#include "macrocal/fit_request.h"
#include "macrocal/parameter_file.h"

namespace macrocal {
namespace {

constexpr double kSigma = 0.05;  // m
constexpr int kBadRow = 37;      // data row (0-based): input line 39

// 16 devices on a 4 × 4 grid (10 m), every directed pair; measured =
// (d − 0.3) / 0.98 + N(0, σ), weight 1/σ². Row `bad` is 1 m (20 σ) long;
// row `skip` is left out.
std::vector<std::string> Rows(int bad) {
  std::mt19937_64 rng(11);
  std::normal_distribution<double> noise(0, kSigma);
  std::vector<std::string> rows;
  for (int t = 0; t < 16; ++t) {
    for (int r = 0; r < 16; ++r) {
      if (t == r) continue;
      const double d = 10 * std::hypot(t % 4 - r % 4, t / 4 - r / 4);
      double e = noise(rng);
      if (static_cast<int>(rows.size()) == bad) e += 1.0;
      std::ostringstream row;
      row.precision(17);
      row << "n" << t << ",n" << r << "," << (d - 0.3) / 0.98 + e << "," << d
          << "," << 1 / (kSigma * kSigma);
      rows.push_back(row.str());
    }
  }
  return rows;
}

std::string Csv(const std::vector<std::string>& rows, int skip = -1) {
  std::string csv = "transmitter,receiver,measured,truth,weight\n";
  for (size_t i = 0; i < rows.size(); ++i) {
    if (static_cast<int>(i) != skip) csv += rows[i] + "\n";
  }
  return csv;
}

class TofExcludeFaults : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("macrocal_tof_exclude_faults_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  FitRequest Request(const std::string& name, const std::string& csv) {
    const std::string path = (dir_ / name).string();
    std::ofstream(path) << csv;
    FitRequest request;
    request.model = "tof";
    request.input = path;
    request.calibration.weights_are_inverse_variances = true;
    return request;
  }
  std::filesystem::path dir_;
};

TEST_F(TofExcludeFaults, ListsTheBadLineAndFitsAsWithoutIt) {
  const std::vector<std::string> rows = Rows(kBadRow);
  FitRequest request = Request("bad.csv", Csv(rows));
  request.exclude_faults = FaultOptions{};
  Result<FitOutcome> fit = Fit(BuiltinRegistry(), request);
  ASSERT_TRUE(fit.ok()) << fit.status().message();
  ASSERT_NE(fit->faults, nullptr);
  EXPECT_EQ(fit->input_rows, 240);
  EXPECT_EQ(fit->data.size(), 239);

  const nlohmann::json j = FitParametersJson(*fit);
  ASSERT_TRUE(j.contains("excluded")) << j.dump(2);
  const nlohmann::json& ex = j["excluded"];
  EXPECT_EQ(ex["alpha"], 0.01);
  EXPECT_TRUE(ex["final"]["passed"].get<bool>()) << ex.dump(2);
  for (const char* key : {"chi2", "dof", "p_value"}) {
    EXPECT_TRUE(ex["final"][key].is_number()) << key;
  }
  ASSERT_EQ(ex["readings"].size(), 1u) << ex.dump(2);
  const nlohmann::json& reading = ex["readings"][0];
  EXPECT_EQ(reading["line"], kBadRow + 2);
  EXPECT_EQ(reading["devices"], nlohmann::json({"n2", "n8"}));
  EXPECT_GT(std::abs(reading["standardised_residual"].get<double>()), 5);
  EXPECT_LT(reading["p_value"].get<double>(), 1e-6);
  EXPECT_TRUE(ex["flagged_devices"].is_array());
  EXPECT_EQ(j["fit"]["observations"], 239);
  EXPECT_NE(FitReportText(*fit).find("1 reading excluded (line 39)"),
            std::string::npos)
      << FitReportText(*fit);

  // The same parameters as a fit of the file without that row.
  Result<FitOutcome> without =
      Fit(BuiltinRegistry(), Request("without.csv", Csv(rows, kBadRow)));
  ASSERT_TRUE(without.ok()) << without.status().message();
  const DeviceRegistry& devices = fit->data.devices();
  const DeviceRegistry& other = without->data.devices();
  ASSERT_EQ(devices.size(), other.size());
  const int slots = fit->result.values.num_slots();
  for (int32_t d = 0; d < devices.size(); ++d) {
    const int32_t e = other.Find(devices.name(d));
    ASSERT_GE(e, 0) << devices.name(d);
    for (int s = 0; s < slots; ++s) {
      EXPECT_EQ(fit->result.values.status(d, s),
                without->result.values.status(e, s));
      EXPECT_NEAR(fit->result.values.value(d, s),
                  without->result.values.value(e, s), 1e-9)
          << devices.name(d) << " slot " << s;
    }
  }

  // Written with the section, the file reads back with the same values.
  const std::string text = j.dump(2);
  Result<ParameterFile> back = ParseParameterFile(text, "excluded.json");
  ASSERT_TRUE(back.ok()) << back.status().message();
  ASSERT_EQ(back->devices.size(), static_cast<size_t>(devices.size()));
  for (int32_t d = 0; d < devices.size(); ++d) {
    for (int s = 0; s < slots; ++s) {
      EXPECT_EQ(back->values.value(d, s), fit->result.values.value(d, s));
    }
  }
}

TEST_F(TofExcludeFaults, CleanNetworkExcludesNothing) {
  FitRequest request = Request("clean.csv", Csv(Rows(-1)));
  request.exclude_faults = FaultOptions{};
  Result<FitOutcome> fit = Fit(BuiltinRegistry(), request);
  ASSERT_TRUE(fit.ok()) << fit.status().message();
  EXPECT_EQ(fit->data.size(), 240);
  const nlohmann::json j = FitParametersJson(*fit);
  EXPECT_TRUE(j["excluded"]["readings"].empty()) << j["excluded"].dump(2);
  // Without the request there is no section.
  request.exclude_faults.reset();
  Result<FitOutcome> plain = Fit(BuiltinRegistry(), request);
  ASSERT_TRUE(plain.ok()) << plain.status().message();
  EXPECT_EQ(plain->faults, nullptr);
  EXPECT_FALSE(FitParametersJson(*plain).contains("excluded"));
}

TEST_F(TofExcludeFaults, RefusesPriorsAggregationAndABadAlpha) {
  FitRequest request = Request("bad.csv", Csv(Rows(kBadRow)));
  request.exclude_faults = FaultOptions{};
  FitRequest prior = request;
  prior.constraints.prior_specs = {"n0:tx_bias=0,1"};
  Result<FitOutcome> a = Fit(BuiltinRegistry(), prior);
  ASSERT_FALSE(a.ok());
  EXPECT_EQ(a.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(a.status().message().find("priors"), std::string::npos)
      << a.status().message();
  FitRequest aggregate = request;
  aggregate.aggregate = Aggregation::kMean;
  Result<FitOutcome> b = Fit(BuiltinRegistry(), aggregate);
  ASSERT_FALSE(b.ok());
  EXPECT_NE(b.status().message().find("aggregat"), std::string::npos)
      << b.status().message();
  FitRequest alpha = request;
  alpha.exclude_faults->alpha = 1.5;
  Result<FitOutcome> c = Fit(BuiltinRegistry(), alpha);
  ASSERT_FALSE(c.ok());
  EXPECT_NE(c.status().message().find("alpha"), std::string::npos)
      << c.status().message();
}

}  // namespace
}  // namespace macrocal
