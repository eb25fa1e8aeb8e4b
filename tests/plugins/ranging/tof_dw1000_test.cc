// units=dw1000: DW1000 antenna-delay register values (TofModel::Derived) in
// the text report and the parameter files, checked against the published
// delays of the UWB pentagon (../shared/data/uwb-dw1000-pentagon, skipped
// when absent) in metres and in centimetres; and the fit's advice notes
// (heavy tails, a bias that follows receive_power).
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <string>

#include "builtin/builtin_plugins.h"
#include "macrocal/fit_report.h"
#include "macrocal/fit_request.h"
#include "ranging/tof_model.h"

namespace macrocal::ranging {
namespace {

const std::string kPath =
    std::string(MACROCAL_SHARED_DATA) + "/uwb-dw1000-pentagon/ranges.csv";

const std::map<std::string, double> kPublished = {{"176", 16441.963665},
                                                  {"177", 16401.094099},
                                                  {"178", 16401.768427},
                                                  {"179", 16384.312134},
                                                  {"180", 16435.109340}};

std::string TempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() /
          ("macrocal_dw1000_" + std::to_string(::getpid()) + "_" + name))
      .string();
}

Result<FitOutcome> FitFile(const std::string& path,
                           const nlohmann::json& options) {
  FitRequest request;
  request.model = "tof";
  request.model_options = options;
  request.input = path;
  return Fit(BuiltinRegistry(), request);
}

bool HasNote(const FitOutcome& fit, const std::string& text) {
  for (const std::string& n : fit.result.notes) {
    if (n.find(text) != std::string::npos) return true;
  }
  return false;
}

TEST(TofDw1000, RegisterValuesAreThePublishedDelaysRounded) {
  if (!std::filesystem::exists(kPath)) GTEST_SKIP() << kPath << " not found";
  Result<FitOutcome> fit = FitFile(
      kPath, {{"tie_tx_rx", true}, {"fixed_gain", true}, {"units", "dw1000"}});
  ASSERT_TRUE(fit.ok()) << fit.status().message();
  const nlohmann::json j = FitParametersJson(*fit);
  EXPECT_EQ(j["model"]["options"]["units"], "dw1000");
  ASSERT_EQ(j["quantities"]["derived"].size(), 2u);
  const std::string csv = FitParametersCsv(*fit);
  const std::string text = FitReportText(*fit);
  EXPECT_NE(text.find("tx_antenna_delay [DW1000]\trx_antenna_delay [DW1000]"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("split equally between TX and RX (Decawave APS014)"),
            std::string::npos);
  EXPECT_EQ(text.find("no register for a gain"), std::string::npos);
  for (const nlohmann::json& device : j["devices"]) {
    const std::string id = device["id"];
    const double published = kPublished.at(id);
    for (const char* name : {"tx_antenna_delay", "rx_antenna_delay"}) {
      const nlohmann::json& q = device["derived"][name];
      EXPECT_EQ(q["unit"], "DW1000");
      EXPECT_EQ(q["value"].get<int64_t>(), std::llround(published)) << id;
      EXPECT_NEAR(q["unrounded"].get<double>(), published, 0.01) << id;
      // σ of the delay: the bias's σ (0.1 m in the README) in units.
      const double sigma = q["sigma"].get<double>();
      const double bias_sigma =
          device["parameters"]["tx_bias"]["sigma"].get<double>();
      EXPECT_NEAR(sigma, bias_sigma / kDw1000UnitMetres, 1e-6 * sigma);
      EXPECT_NE(csv.find(id + "," + name + "," +
                         std::to_string(std::llround(published)) +
                         ",DW1000,derived,"),
                std::string::npos)
          << csv;
    }
    EXPECT_NE(text.find("\n" + id + "\t"), std::string::npos);
  }
  // 26 of the 20 000 ranges are gross errors: the least-squares fit says so.
  EXPECT_TRUE(HasNote(*fit, "use --loss huber or --aggregate median"));
}

TEST(TofDw1000, RangesInCentimetresGiveTheSameRegisters) {
  if (!std::filesystem::exists(kPath)) GTEST_SKIP() << kPath << " not found";
  // measured and truth times 100 (the third and fourth columns).
  std::ifstream in(kPath);
  std::string line;
  std::getline(in, line);
  std::string text = line + "\n";
  while (std::getline(in, line)) {
    std::stringstream fields(line);
    std::string t, r, m, d, rest;
    std::getline(fields, t, ',');
    std::getline(fields, r, ',');
    std::getline(fields, m, ',');
    std::getline(fields, d, ',');
    std::getline(fields, rest);
    std::ostringstream row;
    row.precision(17);
    row << t << ',' << r << ',' << std::stod(m) * 100 << ','
        << std::stod(d) * 100 << ',' << rest << '\n';
    text += row.str();
  }
  const std::string path = TempPath("cm.csv");
  std::ofstream(path) << text;
  Result<FitOutcome> fit = FitFile(path, {{"unit", "cm"},
                                          {"tie_tx_rx", true},
                                          {"fixed_gain", true},
                                          {"units", "dw1000"}});
  std::filesystem::remove(path);
  ASSERT_TRUE(fit.ok()) << fit.status().message();
  const nlohmann::json j = FitParametersJson(*fit);
  for (const nlohmann::json& device : j["devices"]) {
    const double published = kPublished.at(device["id"]);
    const nlohmann::json& q = device["derived"]["rx_antenna_delay"];
    EXPECT_EQ(q["value"].get<int64_t>(), std::llround(published));
    EXPECT_NEAR(q["unrounded"].get<double>(), published, 0.01);
  }
}

// A small network with known delays: 6 devices, all directed pairs at
// distinct distances, ranges = truth + δ_t + δ_r (metres) + noise; the
// tx and rx biases are fitted apart.
std::string Network(bool power_bias, double scale) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise(0.0, 0.001);
  std::uniform_real_distribution<double> power(-100.0, -70.0);
  const double delay[6] = {16400, 16420, 16380, 16450, 16410, 16390};
  std::ostringstream out;
  out.precision(17);
  out << "transmitter,receiver,measured,truth,receive_power\n";
  for (int rep = 0; rep < 20; ++rep) {
    for (int a = 0; a < 6; ++a) {
      for (int b = 0; b < 6; ++b) {
        if (a == b) continue;
        const double truth = 1.0 + 0.37 * a + 0.53 * b + 0.11 * a * b;
        const double p = power(rng);
        double range =
            truth + (delay[a] + delay[b]) * kDw1000UnitMetres + noise(rng);
        if (power_bias) range += 0.01 * (p + 85.0);  // 1 cm per dB
        out << "d" << a << ",d" << b << ',' << range * scale << ','
            << truth * scale << ',' << p << '\n';
      }
    }
  }
  return out.str();
}

TEST(TofDw1000, SeparateBiasesGiveTheirMeanAndGainsAreSaidUnflashable) {
  const std::string path = TempPath("net.csv");
  std::ofstream(path) << Network(false, 1.0);
  Result<FitOutcome> fit = FitFile(path, {{"units", "dw1000"}});
  std::filesystem::remove(path);
  ASSERT_TRUE(fit.ok()) << fit.status().message();
  const std::string text = FitReportText(*fit);
  EXPECT_NE(text.find("no register for a gain"), std::string::npos) << text;
  EXPECT_NE(text.find("the mean of each device's tx_bias and rx_bias"),
            std::string::npos);
  const nlohmann::json j = FitParametersJson(*fit);
  for (const nlohmann::json& device : j["devices"]) {
    const double tx = device["parameters"]["tx_bias"]["value"];
    const double rx = device["parameters"]["rx_bias"]["value"];
    const double unrounded = device["derived"]["tx_antenna_delay"]["unrounded"];
    EXPECT_NEAR(unrounded, -0.5 * (tx + rx) / kDw1000UnitMetres, 1e-6);
    EXPECT_EQ(device["derived"]["rx_antenna_delay"]["value"],
              device["derived"]["tx_antenna_delay"]["value"]);
  }
  EXPECT_FALSE(HasNote(*fit, "heavy-tailed"));
  EXPECT_FALSE(HasNote(*fit, "receive_power"));
}

TEST(TofDw1000, DelaysOfAKnownNetworkWithFixedGains) {
  const std::string path = TempPath("net.csv");
  std::ofstream(path) << Network(false, 1000.0);  // millimetres
  Result<FitOutcome> fit = FitFile(path, {{"unit", "mm"},
                                          {"tie_tx_rx", true},
                                          {"fixed_gain", true},
                                          {"units", "dw1000"}});
  std::filesystem::remove(path);
  ASSERT_TRUE(fit.ok()) << fit.status().message();
  const nlohmann::json j = FitParametersJson(*fit);
  const double delay[6] = {16400, 16420, 16380, 16450, 16410, 16390};
  for (int k = 0; k < 6; ++k) {
    const nlohmann::json& device = j["devices"][static_cast<size_t>(k)];
    ASSERT_EQ(device["id"], "d" + std::to_string(k));
    EXPECT_EQ(device["derived"]["tx_antenna_delay"]["value"].get<int64_t>(),
              static_cast<int64_t>(delay[k]));
  }
}

TEST(TofDw1000, UnitsNeedAKnownDistanceUnit) {
  const std::string path = TempPath("net.csv");
  std::ofstream(path) << Network(false, 1.0);
  Result<FitOutcome> fit = FitFile(path, {{"unit", "ft"}, {"units", "dw1000"}});
  std::filesystem::remove(path);
  ASSERT_FALSE(fit.ok());
  EXPECT_NE(fit.status().message().find("units=dw1000 needs the distance "
                                        "unit m, cm or mm (unit is 'ft')"),
            std::string::npos)
      << fit.status().message();
}

TEST(TofAdvice, ABiasThatFollowsReceivePowerIsNoted) {
  const std::string path = TempPath("power.csv");
  std::ofstream(path) << Network(true, 1.0);
  Result<FitOutcome> fit =
      FitFile(path, {{"tie_tx_rx", true}, {"fixed_gain", true}});
  std::filesystem::remove(path);
  ASSERT_TRUE(fit.ok()) << fit.status().message();
  EXPECT_TRUE(HasNote(*fit, "the range bias depends on the received power"))
      << FitReportText(*fit);
  EXPECT_FALSE(HasNote(*fit, "heavy-tailed"));
}

}  // namespace
}  // namespace macrocal::ranging
