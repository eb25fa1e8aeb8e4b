// Testing new readings against a calibration fitted before
// (TestAgainstCalibration, faults.h) with the test models: a reading shifted
// by 10 σ is flagged against a known calibration and fresh readings are
// clean; σ from the file (and its fallback for older files), the weights or
// the readings; a note on what a small calibration's uncertainty costs;
// event redundancies 1 − w/W_e; a file of another model,
// devices the file lacks and conflicting options are errors.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "macrocal/faults.h"
#include "macrocal/fit_report.h"
#include "macrocal/fit_request.h"
#include "macrocal/parameter_file.h"
#include "testing/test_event_models.h"
#include "testing/test_models.h"

namespace macrocal {
namespace {

using ::testing::HasSubstr;

Registry TestRegistry() {
  Registry r;
  ModelPlugin scale;
  scale.name = "test-scale";
  scale.kind = ObservationKind::kPairs;
  scale.methods = {Method::kJoint};
  scale.create_pair_model =
      [](const nlohmann::json&) -> Result<std::unique_ptr<Model>> {
    return std::unique_ptr<Model>(new testing::ScaleModel);
  };
  EXPECT_TRUE(r.Add(std::move(scale)).ok());
  ModelPlugin sensor;
  sensor.name = "test-sensor";
  sensor.kind = ObservationKind::kEvents;
  sensor.methods = {Method::kJoint};
  sensor.split = SplitRule::kEvent;
  sensor.create_event_model =
      [](const nlohmann::json&) -> Result<std::unique_ptr<EventModel>> {
    return std::unique_ptr<EventModel>(new testing::LinearSensorModel);
  };
  EXPECT_TRUE(r.Add(std::move(sensor)).ok());
  return r;
}

const Registry& Plugins() {
  static const Registry r = TestRegistry();
  return r;
}

constexpr double kSigma = 0.01;

// ScaleModel readings: reference = (1 + 0.1 s) · value + N(0, σ), weight
// 1/σ²; `shift` is added to the reference of data row `shifted` (0-based).
std::string Scales(int sources, int per_source, uint64_t seed, int shifted = -1,
                   double shift = 0, const std::string& prefix = "s") {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0, kSigma);
  std::uniform_real_distribution<double> uniform(1, 10);
  std::string csv = "source,target,value,reference,weight\n";
  int row = 0;
  for (int s = 0; s < sources; ++s) {
    for (int k = 0; k < per_source; ++k, ++row) {
      const double v = uniform(rng);
      double ref = (1 + 0.1 * s) * v + noise(rng);
      if (row == shifted) ref += shift;
      csv += prefix + std::to_string(s) + ",t," + std::to_string(v) + "," +
             std::to_string(ref) + "," + std::to_string(1 / (kSigma * kSigma)) +
             "\n";
    }
  }
  return csv;
}

class FaultsAgainstCalibration : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("macrocal_faults_params_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string Write(const std::string& name, const std::string& text) {
    const std::string path = (dir_ / name).string();
    std::ofstream(path) << text;
    return path;
  }
  // Fits `model` to `csv` and writes its parameter file.
  std::string Calibrate(const std::string& model, const std::string& csv) {
    FitRequest request;
    request.model = model;
    request.input = Write("calibration.csv", csv);
    Result<FitOutcome> fit = Fit(Plugins(), request);
    EXPECT_TRUE(fit.ok()) << fit.status().message();
    if (!fit.ok()) return "";
    return Write("params.json", FitParametersJson(*fit).dump(2));
  }
  Result<FaultReport> Test(const std::string& params, const std::string& csv,
                           NoiseScaleSource sigma,
                           const std::string& model = "") {
    CalibrationTestRequest request;
    request.params = params;
    request.input = Write("readings.csv", csv);
    request.model = model;
    request.sigma = sigma;
    return TestAgainstCalibration(Plugins(), request, {});
  }
  std::filesystem::path dir_;
};

TEST_F(FaultsAgainstCalibration, FitStoresARobustNoiseScale) {
  // √w × residual is N(0, 1) with weights 1/σ².
  const std::string params = Calibrate("test-scale", Scales(4, 100, 1));
  Result<ParameterFile> file = ReadParameterFile(params);
  ASSERT_TRUE(file.ok()) << file.status().message();
  EXPECT_NEAR(file->noise_scale, 1.0, 0.15);
  EXPECT_GT(file->reduced_chi2, 0.7);
}

TEST_F(FaultsAgainstCalibration, FreshReadingsAreCleanAndAShiftedOneIsFlagged) {
  const std::string params = Calibrate("test-scale", Scales(4, 100, 1));
  // Other readings of the same devices (another seed): nothing to flag.
  Result<FaultReport> clean =
      Test(params, Scales(4, 30, 7), NoiseScaleSource::kCalibration);
  ASSERT_TRUE(clean.ok()) << clean.status().message();
  EXPECT_TRUE(clean->initial.passed) << clean->initial.p_value;
  EXPECT_EQ(clean->initial.dof, 120);
  EXPECT_TRUE(clean->flagged_observations.empty());
  EXPECT_TRUE(clean->flagged_devices.empty());
  EXPECT_EQ(clean->rounds.size(), 1u);  // nothing refitted, nothing excluded
  EXPECT_THAT(clean->calibration, HasSubstr("params.json"));
  EXPECT_THAT(clean->initial.sigma_source, HasSubstr("noise_scale"));
  for (double r : clean->redundancy) EXPECT_EQ(r, 1.0);
  // Data row 40 (line 42) by +10 σ: flagged, alone, with w ≈ 10.
  Result<FaultReport> r = Test(params, Scales(4, 30, 7, 40, 10 * kSigma),
                               NoiseScaleSource::kCalibration);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_FALSE(r->initial.passed);
  ASSERT_EQ(r->flagged_observations.size(), 1u);
  EXPECT_EQ(r->flagged_observations[0].line, 42);
  // Residual = prediction − target: the reference 10 σ too high, ± 3 σ of
  // noise.
  EXPECT_NEAR(r->flagged_observations[0].standardised_residual, -10, 3.5);
  EXPECT_NEAR(r->flagged_observations[0].residual, -10 * kSigma, 3 * kSigma);
  EXPECT_EQ(r->flagged_observations[0].redundancy, 1.0);
  // The same with σ = 1 from the weights (inverse variances).
  Result<FaultReport> a = Test(params, Scales(4, 30, 7, 40, 10 * kSigma),
                               NoiseScaleSource::kWeights);
  ASSERT_TRUE(a.ok()) << a.status().message();
  EXPECT_EQ(a->initial.sigma, 1.0);
  ASSERT_EQ(a->flagged_observations.size(), 1u);
  EXPECT_EQ(a->flagged_observations[0].line, 42);
}

TEST_F(FaultsAgainstCalibration, ASmallCalibrationSaysWhatItsUncertaintyCosts) {
  // 4 scales on 40 readings: new residuals' variance ≈ 1.1 × σ² on average.
  Result<FaultReport> small =
      Test(Calibrate("test-scale", Scales(4, 10, 1)), Scales(4, 30, 7),
           NoiseScaleSource::kCalibration);
  ASSERT_TRUE(small.ok()) << small.status().message();
  EXPECT_THAT(small->notes,
              ::testing::Contains(HasSubstr("larger by about 1.1 on average")));
  // 4 on 400: below the 2 % that deserves a note.
  Result<FaultReport> large =
      Test(Calibrate("test-scale", Scales(4, 100, 1)), Scales(4, 30, 7),
           NoiseScaleSource::kCalibration);
  ASSERT_TRUE(large.ok()) << large.status().message();
  EXPECT_THAT(large->notes,
              ::testing::Not(::testing::Contains(HasSubstr("larger by"))));
}

TEST_F(FaultsAgainstCalibration, ADeviceWhoseCalibrationMovedIsABias) {
  // A calibration the fit would absorb (every reading of s2 longer by 5 σ)
  // is a fault against the old one.
  const std::string params = Calibrate("test-scale", Scales(4, 100, 1));
  std::string csv = "source,target,value,reference,weight\n";
  std::mt19937_64 rng(3);
  std::normal_distribution<double> noise(0, kSigma);
  for (int s = 0; s < 4; ++s) {
    for (int k = 0; k < 30; ++k) {
      const double v = 1 + 0.3 * k;
      const double ref = (1 + 0.1 * s) * v + noise(rng) + (s == 2) * 5 * kSigma;
      csv += "s" + std::to_string(s) + ",t," + std::to_string(v) + "," +
             std::to_string(ref) + "," + std::to_string(1 / (kSigma * kSigma)) +
             "\n";
    }
  }
  Result<FaultReport> r = Test(params, csv, NoiseScaleSource::kCalibration);
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_FALSE(r->flagged_devices.empty());
  EXPECT_EQ(r->flagged_devices[0].id, "s2");
  EXPECT_EQ(r->flagged_devices[0].role, "source");
  EXPECT_EQ(r->flagged_devices[0].kind, "bias");
  EXPECT_NEAR(r->flagged_devices[0].effect, -5 * kSigma, 1.5 * kSigma);
}

TEST_F(FaultsAgainstCalibration, SigmaFromTheReadingsOrFromAnOlderFile) {
  const std::string params = Calibrate("test-scale", Scales(4, 100, 1));
  Result<FaultReport> data =
      Test(params, Scales(4, 30, 7), NoiseScaleSource::kData);
  ASSERT_TRUE(data.ok()) << data.status().message();
  EXPECT_THAT(data->initial.sigma_source, HasSubstr("readings tested"));
  EXPECT_NEAR(data->initial.sigma, 1.0, 0.25);
  // A file written before noise_scale existed: √(χ²/dof), said so.
  std::ifstream in(params);
  nlohmann::json j = nlohmann::json::parse(in);
  const double reduced = j["fit"]["reduced_chi2"].get<double>();
  j["fit"].erase("noise_scale");
  const std::string old = Write("old.json", j.dump());
  Result<FaultReport> r =
      Test(old, Scales(4, 30, 7), NoiseScaleSource::kCalibration);
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_DOUBLE_EQ(r->initial.sigma, std::sqrt(reduced));
  EXPECT_THAT(r->initial.sigma_source, HasSubstr("chi2/dof"));
  // Neither: the message says what to give.
  j["fit"].erase("reduced_chi2");
  Result<FaultReport> none =
      Test(Write("none.json", j.dump()), Scales(4, 30, 7),
           NoiseScaleSource::kCalibration);
  ASSERT_FALSE(none.ok());
  EXPECT_THAT(none.status().message(), HasSubstr("--sigma-from-data"));
  // A noise scale that is not a number is bad input.
  j["fit"]["noise_scale"] = "small";
  Result<ParameterFile> bad = ReadParameterFile(Write("bad.json", j.dump()));
  ASSERT_FALSE(bad.ok());
  EXPECT_THAT(bad.status().message(), HasSubstr("/fit/noise_scale"));
}

TEST_F(FaultsAgainstCalibration, WrongModelMissingDevicesAndOptionsAreErrors) {
  const std::string params = Calibrate("test-scale", Scales(4, 100, 1));
  Result<FaultReport> model =
      Test(params, "event,sensor,value\ne1,s0,1\n",
           NoiseScaleSource::kCalibration, "test-sensor");
  ASSERT_FALSE(model.ok());
  EXPECT_THAT(model.status().message(), HasSubstr("model 'test-scale'"));
  EXPECT_THAT(model.status().message(), HasSubstr("not 'test-sensor'"));
  // Devices q0, q1 are not in the file.
  Result<FaultReport> missing =
      Test(params, Scales(2, 5, 7, -1, 0, "q"), NoiseScaleSource::kCalibration);
  ASSERT_FALSE(missing.ok());
  EXPECT_THAT(missing.status().message(),
              HasSubstr("no calibration for 2 device(s)"));
  EXPECT_THAT(missing.status().message(), HasSubstr("q0, q1"));
  CalibrationTestRequest request;
  request.params = params;
  request.input = Write("r.csv", Scales(4, 5, 7));
  request.model_options = {{"unit", "cm"}};
  Result<FaultReport> option = TestAgainstCalibration(Plugins(), request, {});
  ASSERT_FALSE(option.ok());
  EXPECT_THAT(option.status().message(), HasSubstr("model option 'unit'"));
}

TEST_F(FaultsAgainstCalibration, EventReadingsAgainstTheirEventsMean) {
  // Three sensors, calibrated = offset + gain · value; a new event's
  // stimulus is the mean of its calibrated readings: redundancy 1 − 1/3.
  std::mt19937_64 rng(5);
  std::normal_distribution<double> noise(0, 0.05);
  auto events = [&](int first, int count, double shift) {
    std::string csv = "event,sensor,value\n";
    for (int e = first; e < first + count; ++e) {
      const double x = 20 + 5 * std::sin(e);
      for (int s = 0; s < 3; ++s) {
        double y = (x - 0.3 * s) / (1 + 0.05 * s) + noise(rng);
        if (e == first + 3 && s == 1) y += shift;
        csv += "e" + std::to_string(e) + ",s" + std::to_string(s) + "," +
               std::to_string(y) + "\n";
      }
    }
    return csv;
  };
  const std::string params = Calibrate("test-sensor", events(0, 60, 0));
  Result<FaultReport> clean =
      Test(params, events(100, 20, 0), NoiseScaleSource::kCalibration);
  ASSERT_TRUE(clean.ok()) << clean.status().message();
  EXPECT_EQ(clean->initial.dof, 40);  // 60 readings − 20 events
  for (double r : clean->redundancy) EXPECT_NEAR(r, 2.0 / 3.0, 1e-12);
  EXPECT_TRUE(clean->flagged_observations.empty());
  // Sensor s1 in the fourth event (line 2 + 3·3 + 1 = 12) by 1.0 (20 σ):
  // the worst reading (its partners carry half its residual).
  Result<FaultReport> r =
      Test(params, events(100, 20, 1.0), NoiseScaleSource::kCalibration);
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_FALSE(r->flagged_observations.empty());
  double worst = 0;
  int64_t worst_line = 0;
  for (const ReadingTest& t : r->flagged_observations) {
    if (std::abs(t.standardised_residual) > worst) {
      worst = std::abs(t.standardised_residual);
      worst_line = t.line;
    }
  }
  EXPECT_EQ(worst_line, 12);
}

}  // namespace
}  // namespace macrocal
