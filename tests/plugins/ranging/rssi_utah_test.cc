// Real data: received signal strength in a 67 m² office, 32 IEEE 802.15.4
// nodes (../shared/data/rss-utah-office/links.csv, Bocca et al., IEEE TMC
// 2013). Calibration phase (empty room), one channel at a time. Checks the
// figures of docs/rssi-model.md (the `macrocal compare` tables) and what the
// data say about the link direction. Skipped when the data are absent.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "builtin/builtin_plugins.h"
#include "macrocal/calibration.h"
#include "macrocal/comparison.h"
#include "macrocal/csv_table.h"
#include "macrocal/fit_report.h"
#include "macrocal/fit_request.h"
#include "macrocal/pair_observation_io.h"
#include "ranging/rssi_model.h"

namespace macrocal::ranging {
namespace {

std::string DataPath() {
  return std::string(MACROCAL_SHARED_DATA) + "/rss-utah-office/links.csv";
}

// The rows of one phase and channel, as the docs' awk filter selects them
// (header kept, rows in file order).
Result<CsvTable> Select(const std::string& phase, int channel) {
  std::ifstream in(DataPath());
  std::string line, text;
  std::getline(in, line);
  text = line + "\n";
  const std::string key = "," + phase + "," + std::to_string(channel) + ",";
  while (std::getline(in, line)) {
    const auto first = line.find(',');
    if (first != std::string::npos && line.compare(first, key.size(), key) == 0)
      text += line + "\n";
  }
  return CsvTable::Parse(std::move(text), "links.csv");
}

struct Figures {
  MethodComparison none, uniform, iterative, mean, joint;
};

// compare --model rssi --option channel=C --option tx_power=4.5 [--option
// output=rss] [--option swap_direction=true]
Figures Compare(int channel, bool rss, bool swap) {
  Result<CsvTable> table = Select("calibration", channel);
  EXPECT_TRUE(table.ok()) << table.status().message();
  nlohmann::json options = {{"channel", channel},
                            {"tx_power", 4.5},
                            {"swap_direction", swap},
                            {"output", rss ? "rss" : "distance"}};
  Result<std::unique_ptr<Model>> model = RssiModel::Create(options);
  EXPECT_TRUE(model.ok());
  Result<PairObservations> obs =
      ReadPairObservations(*table, (*model)->columns(), {true, false});
  EXPECT_TRUE(obs.ok()) << obs.status().message();
  EXPECT_EQ(obs->size(), 2976);
  EXPECT_EQ(obs->devices.size(), 32);
  ComparisonOptions co;
  co.methods = AllMethods();
  Result<std::vector<MethodComparison>> rows =
      CompareMethods(**model, *obs, co);
  EXPECT_TRUE(rows.ok()) << rows.status().message();
  for (const MethodComparison& r : *rows) {
    EXPECT_TRUE(r.ok) << r.message;
    EXPECT_EQ(r.failed_folds, 0);
    EXPECT_EQ(r.heldout.coverage(), 1.0);
  }
  return {(*rows)[0], (*rows)[1], (*rows)[2], (*rows)[3], (*rows)[4]};
}

TEST(RssiUtahOffice, Channel11TableOfDocs) {
  if (!std::filesystem::exists(DataPath())) {
    GTEST_SKIP() << DataPath() << " not found";
  }
  // Error of the predicted RSS, dB (output=rss: RMSE of the calibrated
  // value, the RSS the model predicts at the true distance).
  const Figures rss = Compare(11, /*rss=*/true, /*swap=*/false);
  EXPECT_NEAR(rss.none.train.rmse, 17.684, 0.005);
  EXPECT_NEAR(rss.uniform.train.rmse, 6.925, 0.005);
  EXPECT_NEAR(rss.mean.train.rmse, 6.507, 0.005);
  EXPECT_NEAR(rss.joint.train.rmse, 6.047, 0.005);
  EXPECT_NEAR(rss.uniform.heldout.rmse, 6.947, 0.005);
  EXPECT_NEAR(rss.mean.heldout.rmse, 6.777, 0.005);
  EXPECT_NEAR(rss.joint.heldout.rmse, 6.532, 0.005);
  // Iterative: the global η held at 2 in its first stage.
  EXPECT_NEAR(rss.iterative.train.rmse, 10.49, 0.01);
  EXPECT_NEAR(rss.iterative.heldout.rmse, 12.47, 0.01);
  // Relative error of the distance estimate.
  const Figures dist = Compare(11, /*rss=*/false, /*swap=*/false);
  EXPECT_NEAR(dist.none.train.avg_rel_error, 8.726, 0.001);
  EXPECT_NEAR(dist.uniform.heldout.avg_rel_error, 1.144, 0.001);
  EXPECT_NEAR(dist.mean.heldout.avg_rel_error, 1.011, 0.001);
  EXPECT_NEAR(dist.joint.train.avg_rel_error, 0.799, 0.001);
  EXPECT_NEAR(dist.joint.heldout.avg_rel_error, 0.894, 0.001);
  EXPECT_NEAR(dist.joint.heldout.median_abs_error, 2.519, 0.001);
  // The ordering the paper found for TOF holds for RSS, held out too.
  EXPECT_LT(rss.joint.heldout.rmse, rss.mean.heldout.rmse);
  EXPECT_LT(rss.mean.heldout.rmse, rss.uniform.heldout.rmse);
  EXPECT_LT(rss.uniform.heldout.rmse, rss.none.heldout.rmse);
}

TEST(RssiUtahOffice, Channel26JointAndTheSingleExponent) {
  if (!std::filesystem::exists(DataPath())) {
    GTEST_SKIP() << DataPath() << " not found";
  }
  const Figures rss = Compare(26, true, false);
  EXPECT_NEAR(rss.joint.train.rmse, 5.288, 0.005);
  EXPECT_NEAR(rss.joint.heldout.rmse, 5.668, 0.005);
  const Figures dist = Compare(26, false, false);
  EXPECT_NEAR(dist.joint.heldout.avg_rel_error, 0.752, 0.001);
  // A single log-distance fit (uniform): η ≈ 1.6–1.8 and ≈ 6 dB scatter,
  // as the data set's notes say.
  Result<CsvTable> table = Select("calibration", 26);
  ASSERT_TRUE(table.ok());
  RssiOptions o;
  o.channel = 26;
  o.tx_power_dbm = 4.5;
  const RssiModel model(o);
  Result<PairObservations> obs =
      ReadPairObservations(*table, model.columns(), {true, false});
  ASSERT_TRUE(obs.ok());
  CalibrationOptions uniform;
  uniform.method = Method::kUniform;
  Result<CalibrationResult> fit = Calibrate(model, *obs, uniform);
  ASSERT_TRUE(fit.ok()) << fit.status().message();
  EXPECT_NEAR(fit->values.value(0, RssiModel::kExponent), 1.7636, 0.0005);
  EXPECT_NEAR(fit->statistics.rms_residual, 5.834, 0.005);
}

TEST(RssiUtahOffice, TheLinkDirectionCannotBeToldApart) {
  if (!std::filesystem::exists(DataPath())) {
    GTEST_SKIP() << DataPath() << " not found";
  }
  // With per-device P_T and G_R and one η, reading the transmitter column as
  // the receiver only relabels P_T ↔ G_R: the joint fit is the same model,
  // every prediction identical.
  Result<CsvTable> table = Select("calibration", 11);
  ASSERT_TRUE(table.ok());
  for (ExponentMode mode :
       {ExponentMode::kGlobal, ExponentMode::kPerReceiver}) {
    RssiOptions a, b;
    a.exponent = b.exponent = mode;
    b.swap_direction = true;
    const RssiModel ma(a), mb(b);
    Result<PairObservations> oa =
        ReadPairObservations(*table, ma.columns(), {true, false});
    Result<PairObservations> ob =
        ReadPairObservations(*table, mb.columns(), {true, false});
    ASSERT_TRUE(oa.ok() && ob.ok());
    Result<CalibrationResult> fa = Calibrate(ma, *oa, {});
    Result<CalibrationResult> fb = Calibrate(mb, *ob, {});
    ASSERT_TRUE(fa.ok() && fb.ok());
    const double ra = fa->statistics.rms_residual;
    const double rb = fb->statistics.rms_residual;
    if (mode == ExponentMode::kGlobal) {
      EXPECT_NEAR(ra, rb, 1e-9);
      for (int64_t i = 0; i < oa->size(); ++i) {
        ASSERT_NEAR(fa->residual[i], fb->residual[i], 1e-8) << i;
      }
    } else {
      // η per receiver is the only asymmetric part: the two readings fit to
      // within 0.01 dB of each other (5.923 vs 5.924 dB).
      EXPECT_NEAR(ra, 5.923, 0.001);
      EXPECT_NEAR(rb, 5.924, 0.001);
    }
  }
}

// --where phase=calibration --where channel=C (FitRequest::where) selects
// the rows the docs' awk filter selects: the same 2976 readings, the same
// parameters, byte for byte.
TEST(RssiUtahOffice, WhereSelectsAChannelAndPhaseAsAwkDoes) {
  if (!std::filesystem::exists(DataPath())) {
    GTEST_SKIP() << DataPath() << " not found";
  }
  Result<CsvTable> table = Select("calibration", 11);
  ASSERT_TRUE(table.ok());
  const std::string selected =
      (std::filesystem::temp_directory_path() /
       ("macrocal_utah_where_" + std::to_string(::getpid()) + ".csv"))
          .string();
  std::ofstream(selected, std::ios::binary) << table->text();
  FitRequest request;
  request.model = "rssi";
  request.model_options = {{"channel", 11}, {"tx_power", 4.5}};
  request.input = selected;
  Result<FitOutcome> awk = Fit(BuiltinRegistry(), request);
  std::filesystem::remove(selected);
  ASSERT_TRUE(awk.ok()) << awk.status().message();
  request.input = DataPath();
  request.where = {{"phase", "calibration"}, {"channel", "11"}};
  Result<FitOutcome> where = Fit(BuiltinRegistry(), request);
  ASSERT_TRUE(where.ok()) << where.status().message();
  EXPECT_EQ(where->data.size(), 2976);
  EXPECT_EQ(where->data.skipped_rows, 29760 - 2976);
  EXPECT_EQ(FitParametersCsv(*where), FitParametersCsv(*awk));
  // The first row kept is on line 2, and the lines of the rows kept are the
  // file's.
  EXPECT_EQ(where->data.table.LineNumber(0), 2);
  EXPECT_GT(where->data.table.LineNumber(2975), 2976);
}

}  // namespace
}  // namespace macrocal::ranging
