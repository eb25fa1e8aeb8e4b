// Fault detection (faults.h) with the test models: redundancy numbers
// against closed forms and a dense event-level computation, a single
// outlier found, two outliers that mask each other both found, and the
// global test's false-alarm rate at α on clean data.
#include "macrocal/faults.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Dense>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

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

class Faults : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("macrocal_faults_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string Write(const std::string& name, const std::string& text) {
    const std::string path = (dir_ / name).string();
    std::ofstream(path) << text;
    return path;
  }
  std::filesystem::path dir_;
};

// Pair data for ScaleModel: reference = scale[source] · value + noise.
struct PairData {
  std::string csv = "source,target,value,reference,weight\n";
  std::vector<std::string> source;
  std::vector<double> value, weight;
};

PairData Scales(int sources, int per_source, double sigma, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0, sigma);
  std::uniform_real_distribution<double> uniform(1, 10);
  PairData d;
  for (int s = 0; s < sources; ++s) {
    for (int k = 0; k < per_source; ++k) {
      const double v = uniform(rng);
      const double w = 1 / (sigma * sigma);
      const double ref = (1 + 0.1 * s) * v + noise(rng);
      d.csv += "s" + std::to_string(s) + ",t," + std::to_string(v) + "," +
               std::to_string(ref) + "," + std::to_string(w) + "\n";
      d.source.push_back("s" + std::to_string(s));
      d.value.push_back(std::stod(std::to_string(v)));
      d.weight.push_back(std::stod(std::to_string(w)));
    }
  }
  return d;
}

FitRequest Request(const std::string& model, const std::string& input,
                   bool a_priori) {
  FitRequest r;
  r.model = model;
  r.input = input;
  r.calibration.weights_are_inverse_variances = a_priori;
  return r;
}

TEST_F(Faults, PairRedundancyIsTheClosedForm) {
  // One scale per source: h_i = w_i v_i² / Σ_{j of the source} w_j v_j².
  const PairData d = Scales(3, 6, 0.01, 1);
  Result<FaultReport> r = DetectFaults(
      Plugins(), Request("test-scale", Write("p.csv", d.csv), true), {});
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_EQ(r->redundancy.size(), d.value.size());
  for (size_t i = 0; i < d.value.size(); ++i) {
    double sum = 0;
    for (size_t j = 0; j < d.value.size(); ++j) {
      if (d.source[j] == d.source[i])
        sum += d.weight[j] * d.value[j] * d.value[j];
    }
    EXPECT_NEAR(r->redundancy[i],
                1 - d.weight[i] * d.value[i] * d.value[i] / sum, 1e-9)
        << i;
  }
  // Redundancies sum to the degrees of freedom.
  double total = 0;
  for (double x : r->redundancy) total += x;
  EXPECT_NEAR(total, static_cast<double>(r->initial.dof), 1e-9);
}

TEST_F(Faults, EventRedundancyMatchesADenseSolveWithTheStimuliAsUnknowns) {
  // Three sensors, calibrated = offset + gain · value, s0 pinned (the
  // reference gauge); unknowns (o1, g1, o2, g2) and one stimulus per event.
  std::mt19937_64 rng(5);
  std::normal_distribution<double> noise(0, 0.05);
  std::string csv = "event,sensor,value\n";
  struct Row {
    int event, sensor;
    double value;
  };
  std::vector<Row> rows;
  for (int e = 0; e < 12; ++e) {
    const double x = 20 + 5 * std::sin(e);
    for (int s = 0; s < 3; ++s) {
      if ((e + s) % 4 == 0) continue;  // not every sensor every event
      const double y = std::stod(
          std::to_string((x - 0.3 * s) / (1 + 0.05 * s) + noise(rng)));
      rows.push_back({e, s, y});
      csv += "e" + std::to_string(e) + ",s" + std::to_string(s) + "," +
             std::to_string(y) + "\n";
    }
  }
  FitRequest request = Request("test-sensor", Write("e.csv", csv), false);
  request.calibration.reference = "s0";
  Result<FaultReport> r = DetectFaults(Plugins(), request, {});
  ASSERT_TRUE(r.ok()) << r.status().message();
  // Dense hat matrix: columns o1 g1 o2 g2, then T_0..T_11.
  const int n = static_cast<int>(rows.size());
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(n, 4 + 12);
  for (int i = 0; i < n; ++i) {
    const Row& row = rows[i];
    if (row.sensor > 0) {
      a(i, 2 * (row.sensor - 1)) = 1;
      a(i, 2 * (row.sensor - 1) + 1) = row.value;
    }
    a(i, 4 + row.event) = -1;
  }
  const Eigen::MatrixXd h = a * (a.transpose() * a).inverse() * a.transpose();
  ASSERT_EQ(r->redundancy.size(), rows.size());
  for (int i = 0; i < n; ++i) {
    EXPECT_NEAR(r->redundancy[i], 1 - h(i, i), 1e-8) << "reading " << i;
  }
}

TEST_F(Faults, ASingleOutlierIsFoundAndExcluded) {
  PairData d = Scales(4, 15, 0.01, 2);
  // Line 20 (data row 19): +10 σ.
  std::vector<std::string> lines;
  std::string text = d.csv, out;
  size_t start = 0;
  int line = 1;
  for (size_t k = 0; k <= text.size(); ++k) {
    if (k == text.size() || text[k] == '\n') {
      std::string l = text.substr(start, k - start);
      if (line == 20) {
        const size_t c = l.rfind(',');
        const size_t b = l.rfind(',', c - 1);
        l = l.substr(0, b + 1) +
            std::to_string(std::stod(l.substr(b + 1, c - b - 1)) + 0.1) +
            l.substr(c);
      }
      if (!l.empty()) out += l + "\n";
      start = k + 1;
      ++line;
    }
  }
  Result<FaultReport> r = DetectFaults(
      Plugins(), Request("test-scale", Write("o.csv", out), true), {});
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_FALSE(r->initial.passed);
  EXPECT_TRUE(r->final_test.passed);
  ASSERT_EQ(r->flagged_observations.size(), 1u) << FaultReportText(*r);
  EXPECT_EQ(r->flagged_observations[0].line, 20);
  // residual = prediction − target: the target was raised by 10 σ.
  EXPECT_LT(r->flagged_observations[0].standardised_residual, -7);
  EXPECT_THAT(FaultReportJson(*r), HasSubstr("\"flagged_observations\""));
}

TEST_F(Faults, TwoOutliersThatMaskEachOtherAreBothFound) {
  // Source s0 has six readings; two of them at +8 σ pull its scale up so
  // that each alone looks less extreme. One at a time, both go.
  PairData d = Scales(2, 6, 0.01, 3);
  std::string out = "source,target,value,reference,weight\n";
  int row = 0;
  for (size_t i = 0; i < d.value.size(); ++i) {
    double ref = (d.source[i] == "s0" ? 1.0 : 1.1) * d.value[i];
    if (i == 1 || i == 3) ref += 0.08 * d.value[i] / 5;
    out += d.source[i] + ",t," + std::to_string(d.value[i]) + "," +
           std::to_string(ref) + "," + std::to_string(d.weight[i]) + "\n";
    ++row;
  }
  Result<FaultReport> r = DetectFaults(
      Plugins(), Request("test-scale", Write("m.csv", out), true), {});
  ASSERT_TRUE(r.ok()) << r.status().message();
  std::vector<int64_t> lines;
  for (const ReadingTest& t : r->flagged_observations) lines.push_back(t.line);
  EXPECT_THAT(lines, ::testing::UnorderedElementsAre(3, 5))
      << FaultReportText(*r);
  EXPECT_TRUE(r->final_test.passed);
}

TEST_F(Faults, GlobalFalseAlarmRateIsAlphaOnCleanData) {
  // 200 clean simulations at α = 0.1: alarms ~ Binomial(200, 0.1), sd 4.2.
  int alarms = 0;
  const int runs = 200;
  FaultOptions o;
  o.alpha = 0.1;
  for (int k = 0; k < runs; ++k) {
    const PairData d = Scales(3, 10, 0.01, 100 + static_cast<uint64_t>(k));
    Result<FaultReport> r = DetectFaults(
        Plugins(), Request("test-scale", Write("c.csv", d.csv), true), o);
    ASSERT_TRUE(r.ok()) << r.status().message();
    alarms += !r->initial.passed;
  }
  EXPECT_NEAR(alarms, 0.1 * runs, 4 * 4.25) << alarms << " of " << runs;
}

TEST_F(Faults, BadOptionsAreRefused) {
  const PairData d = Scales(2, 4, 0.01, 4);
  FaultOptions o;
  o.alpha = 1.5;
  Result<FaultReport> r = DetectFaults(
      Plugins(), Request("test-scale", Write("b.csv", d.csv), true), o);
  ASSERT_FALSE(r.ok());
  EXPECT_THAT(r.status().message(), HasSubstr("alpha"));
  Result<FaultReport> missing = DetectFaults(
      Plugins(), Request("test-scale", (dir_ / "none.csv").string(), true), {});
  ASSERT_FALSE(missing.ok());
  EXPECT_THAT(missing.status().message(), HasSubstr("none.csv"));
}

}  // namespace
}  // namespace macrocal
