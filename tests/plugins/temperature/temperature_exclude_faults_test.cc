// Fitting a temperature array after fault exclusion: one bad reading is left
// out and the fit is that of the file without its row (the model's options,
// which come from the readings, included); a stuck sensor is listed as
// flagged with all its readings excluded.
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

namespace macrocal {
namespace {

// Five co-located sensors, 60 instants, noise 0.05 °C. Row `bad` (0-based
// data row) reads 1 °C high; sensor s3 is stuck at 21.0 °C when `stuck`;
// row `skip` is left out.
std::string Array(int bad, bool stuck, int skip = -1) {
  std::mt19937_64 rng(5);
  std::normal_distribution<double> noise(0, 0.05);
  std::ostringstream csv;
  csv.precision(17);
  csv << "event,sensor,value\n";
  int row = 0;
  for (int e = 0; e < 60; ++e) {
    const double x = 20 + 5 * std::sin(0.2 * e);
    for (int s = 0; s < 5; ++s, ++row) {
      double y =
          stuck && s == 3 ? 21.0 : (x - 0.2 * s) / (1 + 0.02 * s) + noise(rng);
      if (row == bad) y += 1.0;
      if (row != skip) csv << "t" << e << ",s" << s << "," << y << "\n";
    }
  }
  return csv.str();
}

class TemperatureExcludeFaults : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("macrocal_temp_exclude_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  Result<FitOutcome> FitFile(const std::string& name, const std::string& csv,
                             bool exclude) {
    const std::string path = (dir_ / name).string();
    std::ofstream(path) << csv;
    FitRequest request;
    request.model = "temperature";
    request.input = path;
    if (exclude) request.exclude_faults = FaultOptions{};
    return Fit(BuiltinRegistry(), request);
  }
  std::filesystem::path dir_;
};

TEST_F(TemperatureExcludeFaults, BadReadingIsLeftOutAsIfItsRowWereDeleted) {
  constexpr int kBad = 152;  // event t30, sensor s2: line 154
  Result<FitOutcome> fit = FitFile("bad.csv", Array(kBad, false), true);
  ASSERT_TRUE(fit.ok()) << fit.status().message();
  const nlohmann::json j = FitParametersJson(*fit);
  ASSERT_EQ(j["excluded"]["readings"].size(), 1u) << j["excluded"].dump(2);
  EXPECT_EQ(j["excluded"]["readings"][0]["line"], kBad + 2);
  EXPECT_EQ(j["excluded"]["readings"][0]["devices"],
            nlohmann::json::array({"s2"}));
  EXPECT_EQ(fit->data.size(), 299);

  Result<FitOutcome> without =
      FitFile("without.csv", Array(kBad, false, kBad), false);
  ASSERT_TRUE(without.ok()) << without.status().message();
  EXPECT_EQ(fit->model.model_options(), without->model.model_options());
  const DeviceRegistry& devices = fit->data.devices();
  ASSERT_EQ(devices.size(), without->data.devices().size());
  for (int32_t d = 0; d < devices.size(); ++d) {
    const int32_t e = without->data.devices().Find(devices.name(d));
    ASSERT_GE(e, 0);
    for (int s = 0; s < fit->result.values.num_slots(); ++s) {
      EXPECT_EQ(fit->result.values.status(d, s),
                without->result.values.status(e, s));
      EXPECT_NEAR(fit->result.values.value(d, s),
                  without->result.values.value(e, s), 1e-9)
          << devices.name(d) << " slot " << s;
    }
  }
}

TEST_F(TemperatureExcludeFaults, StuckSensorIsListedWithItsReadings) {
  Result<FitOutcome> fit = FitFile("stuck.csv", Array(-1, true), true);
  ASSERT_TRUE(fit.ok()) << fit.status().message();
  const nlohmann::json j = FitParametersJson(*fit);
  const nlohmann::json& ex = j["excluded"];
  ASSERT_FALSE(ex["flagged_devices"].empty()) << ex.dump(2);
  EXPECT_EQ(ex["flagged_devices"][0]["id"], "s3");
  EXPECT_EQ(ex["flagged_devices"][0]["role"], "sensor");
  EXPECT_EQ(ex["flagged_devices"][0]["kind"], "stuck");
  int64_t of_s3 = 0;
  for (const nlohmann::json& r : ex["readings"]) {
    of_s3 += r["devices"] == nlohmann::json::array({"s3"});
  }
  EXPECT_EQ(of_s3, 60) << ex.dump(2);
  EXPECT_TRUE(ex["final"]["passed"].get<bool>()) << ex.dump(2);
  // Without any reading, the stuck sensor's parameters are unidentified.
  const int32_t s3 = fit->data.devices().Find("s3");
  ASSERT_GE(s3, 0);
  EXPECT_EQ(fit->result.values.status(s3, 0), ParameterStatus::kUnidentified);
}

}  // namespace
}  // namespace macrocal
