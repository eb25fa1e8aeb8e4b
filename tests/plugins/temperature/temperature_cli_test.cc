// The temperature paths of the macrocal program, end to end through the
// built binary: simulate → fit → apply → compare (blocked folds), the
// model's flags from the registry, and bad input reported with
// file:line:column and exit code 2.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "testing/cli_fixture.h"

namespace {

namespace fs = std::filesystem;
using macrocal::testing::RunResult;

class TemperatureCli : public macrocal::testing::CliFixture {
 protected:
  std::string Simulated(const std::string& extra = "") {
    const std::string csv = Path("sim.csv");
    const RunResult s =
        Run("simulate temperature --seed 3 --sensors 6 --events 120 " + extra +
            " -o " + csv + " --truth-params " + Path("truth.json"));
    EXPECT_EQ(s.exit_code, 0) << s.err;
    return csv;
  }
  void ExpectBadInput(const std::string& content, const std::string& where,
                      const std::string& what) {
    const std::string in = Write("in.csv", content);
    const std::string out = Path("params.json");
    const RunResult r = Run("fit --model temperature " + in + " -o " + out);
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_NE(r.err.find(in + where), std::string::npos)
        << "expected '" << in + where << "' in: " << r.err;
    EXPECT_NE(r.err.find(what), std::string::npos)
        << "expected '" << what << "' in: " << r.err;
    EXPECT_FALSE(fs::exists(out));
  }
};

// The rows of a CSV file by column name.
std::vector<std::map<std::string, std::string>> ReadCsv(
    const std::string& text) {
  std::stringstream in(text);
  std::string line;
  std::getline(in, line);
  std::vector<std::string> names;
  {
    std::stringstream h(line);
    std::string f;
    while (std::getline(h, f, ',')) names.push_back(f);
  }
  std::vector<std::map<std::string, std::string>> rows;
  while (std::getline(in, line)) {
    std::stringstream l(line);
    std::map<std::string, std::string> row;
    std::string f;
    for (size_t c = 0; c < names.size() && std::getline(l, f, ','); ++c) {
      row[names[c]] = f;
    }
    rows.push_back(std::move(row));
  }
  return rows;
}

// RMS over events of the spread (max − min) of `column`.
double SpreadWithinEvents(
    const std::vector<std::map<std::string, std::string>>& rows,
    const std::string& column) {
  std::map<std::string, std::pair<double, double>> range;
  for (const auto& row : rows) {
    const double v = std::stod(row.at(column));
    auto [it, added] = range.emplace(row.at("event"), std::make_pair(v, v));
    if (!added) {
      it->second.first = std::min(it->second.first, v);
      it->second.second = std::max(it->second.second, v);
    }
  }
  double sum = 0;
  for (const auto& [event, r] : range) {
    sum += (r.second - r.first) * (r.second - r.first);
  }
  return std::sqrt(sum / static_cast<double>(range.size()));
}

TEST_F(TemperatureCli, SimulateFitApplyCompare) {
  const std::string csv = Simulated();
  const auto truth = nlohmann::json::parse(Read(Path("truth.json")));
  EXPECT_EQ(truth["model"]["name"], "temperature");
  EXPECT_EQ(truth["devices"].size(), 6u);
  EXPECT_EQ(truth["format"], "macrocal-parameters");
  EXPECT_EQ(Read(csv).substr(0, 31), "event,sensor,value,truth,time\ne");

  const RunResult f =
      Run("fit --model temperature -o " + Path("p.json") + " " + csv);
  ASSERT_EQ(f.exit_code, 0) << f.err;
  const auto p = nlohmann::json::parse(Read(Path("p.json")));
  EXPECT_EQ(p["model"]["name"], "temperature") << p.dump(1).substr(0, 2000);
  EXPECT_EQ(p["model"]["options"]["centre"], 21.0);  // the median, rounded
  EXPECT_EQ(p["model"]["options"]["unit"], "°C");

  // apply: calibrated readings of one event agree far better than raw.
  const RunResult a = Run("apply --params " + Path("p.json") + " " + csv +
                          " -o " + Path("cal.csv"));
  ASSERT_EQ(a.exit_code, 0) << a.err;
  const auto rows = ReadCsv(Read(Path("cal.csv")));
  ASSERT_FALSE(rows.empty());
  ASSERT_TRUE(rows[0].count("calibrated")) << Read(Path("cal.csv"));
  const double raw = SpreadWithinEvents(rows, "value");
  const double calibrated = SpreadWithinEvents(rows, "calibrated");
  EXPECT_LT(calibrated, raw / 5) << raw << " " << calibrated;

  // compare with blocked folds: joint beats none on held-out time.
  const RunResult c =
      Run("compare --model temperature --folds blocked "
          "--format json " +
          csv);
  ASSERT_EQ(c.exit_code, 0) << c.err;
  const auto cj = nlohmann::json::parse(c.out);
  EXPECT_EQ(cj["blocked"], true);
  const auto& m = cj["methods"];
  ASSERT_TRUE(m.contains("none") && m.contains("joint") &&
              m.contains("reference"))
      << c.out;
  EXPECT_LT(m["joint"]["heldout"]["rmse"].get<double>(),
            m["none"]["heldout"]["rmse"].get<double>() / 5)
      << c.out;
  // One complete array (every sensor reads every instant): the chained
  // reference fit and the joint one nearly coincide.
  EXPECT_LE(m["joint"]["heldout"]["rmse"].get<double>(),
            m["reference"]["heldout"]["rmse"].get<double>() * 1.01);
}

TEST_F(TemperatureCli, ReferenceGaugeOffsetsOnlyAndGroups) {
  const std::string csv = Simulated("--groups 2");
  const RunResult t =
      Run("fit --model temperature --method reference --gauge reference "
          "--reference s1 " +
          csv);
  ASSERT_EQ(t.exit_code, 0) << t.err;
  EXPECT_NE(t.out.find("first: s1"), std::string::npos) << t.out;
  EXPECT_NE(t.out.find("\ns1\t0 (gauge)\t1 (gauge)\t"), std::string::npos)
      << t.out;
  // Two groups of sensors, two components.
  EXPECT_NE(t.out.find("2 components (0, 1) of 3 devices each"),
            std::string::npos)
      << t.out;
  const RunResult o = Run("fit --model temperature --no-gain --format json " +
                          csv + " -o " + Path("o.json"));
  ASSERT_EQ(o.exit_code, 0) << o.err;
  const auto j = nlohmann::json::parse(Read(Path("o.json")));
  EXPECT_EQ(j["model"]["options"]["gain"], false);
  // The `array` layout is the same simulator.
  const RunResult s =
      Run("simulate array --seed 3 --sensors 6 --events 120 --groups 2 -o " +
          Path("array.csv"));
  ASSERT_EQ(s.exit_code, 0) << s.err;
  EXPECT_EQ(Read(Path("array.csv")), Read(csv));
}

TEST_F(TemperatureCli, TheBundledExampleIsTheSimulatorsOutput) {
  // examples/temperature/README.md gives this command.
  const RunResult s = Run(
      "simulate temperature --seed 1 --sensors 8 --groups 2 --events 96 -o " +
      Path("a.csv") + " --truth-params " + Path("a.json"));
  ASSERT_EQ(s.exit_code, 0) << s.err;
  const std::string dir =
      std::string(MACROCAL_SOURCE_DIR) + "/examples/temperature/";
  EXPECT_EQ(Read(Path("a.csv")), Read(dir + "array-seed1.csv"));
  EXPECT_EQ(Read(Path("a.json")), Read(dir + "array-seed1-truth.json"));
}

TEST_F(TemperatureCli, UniformIsNotAMethodOfEventModels) {
  const std::string csv = Simulated();
  const RunResult r = Run("fit --model temperature --method uniform " + csv);
  EXPECT_EQ(r.exit_code, 2) << r.err;
}

TEST_F(TemperatureCli, BadInputNamesFileLineAndColumn) {
  ExpectBadInput("event,sensor,value\ne1,a,20.5\ne1,b,abc\n", ":3:3", "abc");
  ExpectBadInput("event,sensor,value\ne1,a,20.5\ne1,b,\n", ":3:3", "empty");
  ExpectBadInput("event,sensor\ne1,a\n", ":1", "value");
  ExpectBadInput("event,sensor,value\ne1,a,20\ne1,a,21\n", ":3", "a");
  ExpectBadInput("event,sensor,value,time\ne1,a,20,x\ne1,b,21,0\n", ":2:4",
                 "x");
}

}  // namespace
