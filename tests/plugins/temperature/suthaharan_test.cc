// Real data: four TelosB motes (Suthaharan et al., ISSNIP 2010), motes 1
// and 2 side by side indoors, 3 and 4 side by side outdoors, a reading
// every 5 s for about 6 h. Rows with label = 1 (anomalies injected on
// purpose in motes 1 and 4) are left out, as a user would
// (docs/temperature-model.md). The fit must find the two sites as two
// components, and calibration must make co-located motes agree better on
// held-out events (blocked folds: contiguous stretches of time) than their
// raw readings do. The figures are those of docs/temperature-model.md.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>

#include "builtin/builtin_plugins.h"
#include "macrocal/compare_request.h"
#include "macrocal/fit_request.h"

namespace macrocal {
namespace {

namespace fs = std::filesystem;

std::string DataPath() {
  return std::string(MACROCAL_SHARED_DATA) +
         "/temperature-suthaharan/singlehop.csv";
}

class Suthaharan : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!fs::exists(DataPath())) {
      GTEST_SKIP() << "real data not found at " << DataPath()
                   << " (set MACROCAL_SHARED_DATA)";
    }
    dir_ = fs::temp_directory_path() /
           ("macrocal_suthaharan_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
    // label = 0 rows only (the anomalies are not calibration data), and
    // each site on its own.
    std::ifstream in(DataPath());
    std::string header, line;
    std::getline(in, header);
    if (!header.empty() && header.back() == '\r') header.pop_back();
    ASSERT_EQ(header, "event,sensor,value,humidity,label,site");
    std::ofstream all(Path("clean.csv")), indoor(Path("indoor.csv")),
        outdoor(Path("outdoor.csv"));
    for (std::ofstream* f : {&all, &indoor, &outdoor}) *f << header << "\n";
    while (std::getline(in, line)) {
      if (!line.empty() && line.back() == '\r') line.pop_back();
      std::stringstream fields(line);
      std::string field[6];
      for (std::string& f : field) std::getline(fields, f, ',');
      if (field[4] != "0") continue;
      all << line << "\n";
      (field[5] == "indoor" ? indoor : outdoor) << line << "\n";
    }
  }
  void TearDown() override {
    if (!dir_.empty()) fs::remove_all(dir_);
  }
  std::string Path(const std::string& name) const {
    return (dir_ / name).string();
  }

  // none and joint on held-out blocks of events (5 blocked folds).
  CompareOutcome CompareBlocked(const std::string& file) {
    CompareRequest request;
    request.model = "temperature";
    request.input = Path(file);
    request.methods = {Method::kNone, Method::kReference, Method::kJoint};
    request.folds = 5;
    request.blocked = true;
    Result<CompareOutcome> c = Compare(BuiltinRegistry(), request);
    EXPECT_TRUE(c.ok()) << c.status().message();
    return c.ok() ? std::move(c).value() : CompareOutcome{};
  }

  fs::path dir_;
};

TEST_F(Suthaharan, FindsTheTwoSitesAsTwoComponents) {
  FitRequest request;
  request.model = "temperature";
  request.input = Path("clean.csv");
  Result<FitOutcome> fit = Fit(BuiltinRegistry(), request);
  ASSERT_TRUE(fit.ok()) << fit.status().message();
  const CalibrationResult& r = fit->result;
  ASSERT_EQ(r.gauge.size(), 2u);
  for (const ComponentGauge& g : r.gauge) EXPECT_EQ(g.num_devices, 2);
  const DeviceRegistry& motes = fit->data.events.devices;
  ASSERT_EQ(motes.size(), 4);
  // Gains are identified (the day warms and cools) and near 1; the mean
  // gauge puts each site's mean gain at 1.
  for (int32_t d = 0; d < motes.size(); ++d) {
    EXPECT_EQ(r.values.status(d, 1), ParameterStatus::kEstimated)
        << motes.name(d);
    EXPECT_GT(r.values.value(d, 1), 0.8) << motes.name(d);
    EXPECT_LT(r.values.value(d, 1), 1.2) << motes.name(d);
    std::cout << motes.name(d) << ": offset " << r.values.value(d, 0)
              << " gain " << r.values.value(d, 1) << "\n";
  }
  // Indoors the stimulus varied little (sd ≈ 0.5 °C) against the motes'
  // disagreement (≈ 0.1 °C): the gains are flagged as poorly identified
  // (the shrinkage of the scale pin); outdoors they are not.
  std::string notes;
  for (const std::string& note : r.notes) notes += note + "\n";
  EXPECT_NE(notes.find("gain[mote1], gain[mote2] are poorly identified"),
            std::string::npos)
      << notes;
  EXPECT_EQ(notes.find("gain[mote3]"), std::string::npos) << notes;
  EXPECT_EQ(notes.find("is not identified"), std::string::npos) << notes;
  std::cout << "centre " << fit->model.model_options()["centre"]
            << ", rms residual " << r.statistics.rms_residual << " °C, "
            << fit->events.events_used << " events used, "
            << fit->events.single_reading_events << " single\n";
}

TEST_F(Suthaharan, CoLocatedMotesAgreeBetterAfterCalibrationOnHeldOutTime) {
  for (const char* file : {"clean.csv", "indoor.csv", "outdoor.csv"}) {
    SCOPED_TRACE(file);
    const CompareOutcome c = CompareBlocked(file);
    ASSERT_EQ(c.methods.size(), 3u);
    const MethodRow& none = c.methods[0];
    const MethodRow& reference = c.methods[1];
    const MethodRow& joint = c.methods[2];
    ASSERT_TRUE(none.ok && reference.ok && joint.ok)
        << none.message << reference.message << joint.message;
    std::cout << file << " held-out pairwise disagreement (°C), rms / mean "
              << "|d|: none " << none.heldout.rmse << " / "
              << none.heldout.mean_abs_error << ", reference "
              << reference.heldout.rmse << " / "
              << reference.heldout.mean_abs_error << ", joint "
              << joint.heldout.rmse << " / " << joint.heldout.mean_abs_error
              << "; coverage " << joint.heldout.coverage() << "\n";
    EXPECT_LT(joint.heldout.mean_abs_error, none.heldout.mean_abs_error);
    EXPECT_LT(joint.heldout.rmse, none.heldout.rmse);
    EXPECT_LT(joint.train.rmse, none.train.rmse);
    EXPECT_EQ(joint.failed_folds, 0);
  }
}

}  // namespace
}  // namespace macrocal
