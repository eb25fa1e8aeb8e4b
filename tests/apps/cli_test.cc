// The macrocal program end to end: every bad-input case gives a clear error
// naming file, line and column, exit code 2, and leaves no output behind; the
// happy path simulate -> fit -> apply -> compare works and its files parse.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "testing/cli_fixture.h"

namespace {

namespace fs = std::filesystem;
using macrocal::testing::RunResult;

class CliTest : public macrocal::testing::CliFixture {
 protected:
  // A bad input must exit 2, name the place, and write nothing.
  void ExpectBadInput(const std::string& content, const std::string& where,
                      const std::string& what) {
    const std::string in = Write("in.csv", content);
    const std::string out = Path("params.json");
    const RunResult r = Run("fit --model tof " + in + " -o " + out);
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_NE(r.err.find(in + where), std::string::npos)
        << "expected '" << in + where << "' in: " << r.err;
    EXPECT_NE(r.err.find(what), std::string::npos)
        << "expected '" << what << "' in: " << r.err;
    EXPECT_FALSE(fs::exists(out));
    // Nothing half-written next to it either.
    for (const auto& e : fs::directory_iterator(dir_)) {
      EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos)
          << e.path();
    }
  }
};

const char* kHeader = "transmitter,receiver,measured,truth\n";

TEST_F(CliTest, MissingColumn) {
  ExpectBadInput("transmitter,receiver,truth\na,b,1\n", ":1",
                 "missing column 'measured'");
}
TEST_F(CliTest, NonNumericField) {
  ExpectBadInput(std::string(kHeader) + "a,b,1.5,2\na,c,abc,2\n", ":3:3",
                 "'abc' is not a number");
}
TEST_F(CliTest, EmptyField) {
  ExpectBadInput(std::string(kHeader) + "a,b,,2\n", ":2:3", "empty");
}
TEST_F(CliTest, NanValue) {
  ExpectBadInput(std::string(kHeader) + "a,b,nan,2\n", ":2:3", "not finite");
}
TEST_F(CliTest, InfiniteValue) {
  ExpectBadInput(std::string(kHeader) + "a,b,1,inf\n", ":2:4", "not finite");
}
TEST_F(CliTest, TruthNotPositive) {
  ExpectBadInput(std::string(kHeader) + "a,b,1,2\nb,a,1,0\n", ":3:4",
                 "truth must be > 0");
  ExpectBadInput(std::string(kHeader) + "a,b,1,-2\n", ":2:4",
                 "truth must be > 0");
}
TEST_F(CliTest, DevicePairedWithItself) {
  ExpectBadInput(std::string(kHeader) + "a,b,1,2\nc,c,1,2\n", ":3:2",
                 "'c' is paired with itself");
}
TEST_F(CliTest, WrongNumberOfFields) {
  ExpectBadInput(std::string(kHeader) + "a,b,1\n", ":2", "expected 4 fields");
}
TEST_F(CliTest, WeightNotPositive) {
  ExpectBadInput("transmitter,receiver,measured,truth,weight\na,b,1,2,0\n",
                 ":2:5", "weight must be > 0");
}
TEST_F(CliTest, EmptyFile) { ExpectBadInput("", "", "empty"); }
TEST_F(CliTest, HeaderOnly) { ExpectBadInput(kHeader, "", "no observations"); }

TEST_F(CliTest, FileThatDoesNotExist) {
  const RunResult r =
      Run("fit --model tof " + Path("nope.csv") + " -o " + Path("p.json"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find(Path("nope.csv")), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(Path("p.json")));
}

TEST_F(CliTest, FailedRunLeavesAnExistingOutputUntouched) {
  Write("p.json", "old");
  Write("in.csv", std::string(kHeader) + "a,b,x,2\n");
  const RunResult r = Run("fit " + Path("in.csv") + " -o " + Path("p.json"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(Read(Path("p.json")), "old");
}

TEST_F(CliTest, MethodNeedingTruthOnDataWithoutIt) {
  Write("in.csv", "transmitter,receiver,measured\na,b,1\nb,a,2\n");
  const RunResult r = Run("fit --method joint " + Path("in.csv"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("truth"), std::string::npos) << r.err;
  const RunResult c = Run("compare " + Path("in.csv"));
  EXPECT_EQ(c.exit_code, 2);
  EXPECT_NE(c.err.find("truth"), std::string::npos) << c.err;
}

TEST_F(CliTest, UnknownMethodAndModel) {
  Write("in.csv", std::string(kHeader) + "a,b,1,2\n");
  EXPECT_EQ(Run("fit --method magic " + Path("in.csv")).exit_code, 2);
  EXPECT_EQ(Run("fit --model sonar " + Path("in.csv")).exit_code, 2);
  EXPECT_EQ(Run("fit").exit_code, 2);
}

TEST_F(CliTest, SimulateFitApplyCompare) {
  const std::string obs = Path("obs.csv");
  ASSERT_EQ(Run("simulate calamari --seed 3 -o " + obs + " --truth-params " +
                Path("truth.json"))
                .exit_code,
            0);
  const RunResult fit = Run("fit --model tof --unit cm --method joint " + obs +
                            " -o " + Path("params.json"));
  ASSERT_EQ(fit.exit_code, 0) << fit.err;
  const auto params = nlohmann::json::parse(Read(Path("params.json")));
  EXPECT_EQ(params["format"], "macrocal-parameters");
  EXPECT_EQ(params["method"], "joint");
  EXPECT_EQ(params["gauge"]["policy"], "sum-to-zero");
  EXPECT_EQ(params["devices"].size(), 32u);
  EXPECT_EQ(params["parameters"][0]["unit"], "cm");
  EXPECT_TRUE(
      params["devices"][0]["parameters"]["tx_bias"]["value"].is_number());
  EXPECT_EQ(params["fit"]["observations"], 992);

  const RunResult csv = Run("fit --unit cm --format csv " + obs);
  ASSERT_EQ(csv.exit_code, 0);
  EXPECT_EQ(csv.out.substr(0, csv.out.find('\n')),
            "device,parameter,value,unit,status,sigma");

  ASSERT_EQ(Run("apply --params " + Path("params.json") + " " + obs + " -o " +
                Path("calibrated.csv"))
                .exit_code,
            0);
  std::istringstream calibrated(Read(Path("calibrated.csv")));
  std::istringstream original(Read(obs));
  std::string a, b;
  std::getline(calibrated, a);
  std::getline(original, b);
  EXPECT_EQ(a, b + ",calibrated");
  int rows = 0;
  while (std::getline(calibrated, a) && std::getline(original, b)) {
    ASSERT_EQ(a.substr(0, b.size()), b);
    EXPECT_GT(a.size(), b.size() + 1);
    ++rows;
  }
  EXPECT_EQ(rows, 992);

  // The true parameters apply too and reproduce the truth up to noise.
  ASSERT_EQ(Run("apply --params " + Path("truth.json") + " " + obs + " -o " +
                Path("truth_cal.csv"))
                .exit_code,
            0);

  const RunResult cmp =
      Run("compare --model tof --unit cm --format json " + obs);
  ASSERT_EQ(cmp.exit_code, 0) << cmp.err;
  const auto table = nlohmann::json::parse(cmp.out);
  for (const char* m : {"none", "uniform", "iterative", "mean", "joint"}) {
    ASSERT_TRUE(table["methods"].contains(m)) << m;
    EXPECT_TRUE(table["methods"][m]["train"]["avg_rel_error"].is_number());
    EXPECT_TRUE(table["methods"][m]["heldout"]["rmse"].is_number());
  }
  EXPECT_LT(table["methods"]["joint"]["train"]["avg_rel_error"].get<double>(),
            table["methods"]["none"]["train"]["avg_rel_error"].get<double>());
}

TEST_F(CliTest, FullTofModelFitsAppliesAndRejectsTofOnlyFlags) {
  const std::string obs = Path("obs.csv");
  ASSERT_EQ(Run("simulate calamari --seed 5 -o " + obs).exit_code, 0);
  const RunResult fit = Run("fit --model tof-full --unit cm " + obs + " -o " +
                            Path("params.json"));
  ASSERT_EQ(fit.exit_code, 0) << fit.err;
  const auto params = nlohmann::json::parse(Read(Path("params.json")));
  EXPECT_EQ(params["model"]["name"], "tof-full");
  EXPECT_EQ(params["model"]["options"]["unit"], "cm");
  ASSERT_EQ(params["parameters"].size(), 6u);
  EXPECT_EQ(params["parameters"][4]["name"], "tx_frequency");
  EXPECT_EQ(params["parameters"][4]["unit"], "kHz");
  EXPECT_GT(params["fit"]["nonlinear_iterations"].get<int>(), 1);
  EXPECT_TRUE(params["fit"]["nonlinear_converged"].get<bool>());
  EXPECT_EQ(params["gauge"]["components"][0]["directions"].size(), 3u);
  ASSERT_EQ(Run("apply --params " + Path("params.json") + " " + obs + " -o " +
                Path("calibrated.csv"))
                .exit_code,
            0);
  std::istringstream calibrated(Read(Path("calibrated.csv")));
  std::string header;
  std::getline(calibrated, header);
  EXPECT_TRUE(header.ends_with(",calibrated")) << header;
  const RunResult bad = Run("fit --model tof-full --tie-tx-rx " + obs);
  EXPECT_EQ(bad.exit_code, 2);
  // --tie-tx-rx is an option of tof: tof-full's command line has no such
  // flag.
  EXPECT_NE(bad.err.find("not expected: --tie-tx-rx"), std::string::npos)
      << bad.err;
}

TEST_F(CliTest, UnconstrainedDeviceIsReportedNotInvented) {
  // "z" only transmits: its receive parameters get no value.
  std::string csv = kHeader;
  // Six devices, all 30 ordered pairs: more rows than the 22 identifiable
  // parameters (with four devices, 12 rows could not determine 14).
  const char* ids[] = {"a", "b", "c", "d", "e", "f"};
  for (int i = 0; i < 6; ++i) {
    for (int j = 0; j < 6; ++j) {
      if (i == j) continue;
      // Irregular numbers: readings that are exactly additive in (i, j)
      // would make the gains genuinely inseparable.
      const int k = 6 * i + j;
      csv += std::string(ids[i]) + "," + ids[j] + "," +
             std::to_string(150 + (k * 37) % 23 + 4 * i) + "," +
             std::to_string(100 + (k * 53) % 17 + 2 * j) + "\n";
    }
  }
  csv += "z,a,130,90\nz,b,160,110\nz,c,120,70\n";
  Write("in.csv", csv);
  const RunResult r = Run("fit " + Path("in.csv") + " -o " + Path("p.json"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto p = nlohmann::json::parse(Read(Path("p.json")));
  const auto& z = p["devices"][6];
  ASSERT_EQ(z["id"], "z");
  EXPECT_TRUE(z["parameters"]["rx_bias"]["value"].is_null());
  EXPECT_EQ(z["parameters"]["rx_bias"]["status"], "unidentified");
  EXPECT_TRUE(z["parameters"]["tx_bias"]["value"].is_number());
}

TEST_F(CliTest, ApplyRejectsABadParameterFile) {
  Write("in.csv", std::string(kHeader) + "a,b,1,2\n");
  Write("p.json", "{\"format\": \"something-else\"}");
  const RunResult r = Run("apply --params " + Path("p.json") + " " +
                          Path("in.csv") + " -o " + Path("out.csv"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find(Path("p.json")), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(Path("out.csv")));
}

TEST_F(CliTest, WritingToDevNullLeavesItADevice) {
  const std::string obs = Path("obs.csv");
  ASSERT_EQ(Run("simulate calamari -o " + obs).exit_code, 0);
  ASSERT_EQ(Run("fit --unit cm " + obs + " -o /dev/null").exit_code, 0);
  EXPECT_TRUE(fs::is_character_file("/dev/null"));
}

TEST_F(CliTest, ApplyNeedsNoTruth) {
  const std::string obs = Path("obs.csv");
  ASSERT_EQ(Run("simulate calamari -o " + obs).exit_code, 0);
  ASSERT_EQ(Run("fit --unit cm " + obs + " -o " + Path("p.json")).exit_code, 0);
  // New readings whose truth column is empty or zero: apply ignores it.
  Write("new.csv",
        "transmitter,receiver,measured,truth\nn0,n1,80,\nn1,n0,90,0\n");
  const RunResult r = Run("apply --params " + Path("p.json") + " " +
                          Path("new.csv") + " -o " + Path("out.csv"));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(Read(Path("out.csv")).find("n0,n1,80,,"), std::string::npos);
}

TEST_F(CliTest, ListOptionsDoNotSwallowTheInput) {
  const std::string obs = Path("obs.csv");
  ASSERT_EQ(Run("simulate calamari -o " + obs).exit_code, 0);
  const RunResult r = Run("compare --unit cm --methods none,joint " + obs +
                          " --folds 0 --format json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["methods"].size(), 2u);
}

TEST_F(CliTest, RobustFitWritesResiduals) {
  const std::string obs = Path("obs.csv");
  ASSERT_EQ(Run("simulate calamari -o " + obs).exit_code, 0);
  const RunResult r = Run("fit --unit cm --loss tukey " + obs + " -o " +
                          Path("p.json") + " --residuals " + Path("res.csv"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::istringstream res(Read(Path("res.csv")));
  std::string header;
  std::getline(res, header);
  EXPECT_EQ(header, std::string(Read(obs).substr(0, Read(obs).find('\n'))) +
                        ",residual,robust_weight");
  const auto p = nlohmann::json::parse(Read(Path("p.json")));
  EXPECT_EQ(p["fit"]["loss"], "tukey");
  EXPECT_GT(p["fit"]["irls_iterations"].get<int>(), 0);
  EXPECT_EQ(Run("fit --loss l1 " + obs).exit_code, 2);
}

TEST_F(CliTest, UncertaintyIsReportedInEveryFormat) {
  const std::string obs = Path("obs.csv");
  ASSERT_EQ(Run("simulate calamari --seed 4 -o " + obs).exit_code, 0);
  const RunResult text = Run("fit --unit cm " + obs);
  ASSERT_EQ(text.exit_code, 0) << text.err;
  EXPECT_NE(text.out.find(" ± "), std::string::npos);
  EXPECT_NE(text.out.find("rank 126 of 128 unknowns"), std::string::npos);
  ASSERT_EQ(Run("fit --unit cm " + obs + " -o " + Path("p.json")).exit_code, 0);
  const auto p = nlohmann::json::parse(Read(Path("p.json")));
  const auto& d0 = p["devices"][0];
  EXPECT_GT(d0["parameters"]["rx_gain"]["sigma"].get<double>(), 0.0);
  EXPECT_EQ(d0["correlation"].size(), 4u);
  EXPECT_DOUBLE_EQ(d0["correlation"][1][1].get<double>(), 1.0);
  EXPECT_EQ(p["gauge"]["components"][0]["rank"], 126);
  EXPECT_NE(p["fit"]["uncertainty"]["scale"].get<std::string>().find("chi2"),
            std::string::npos);
  ASSERT_EQ(
      Run("fit --unit cm --uncertainty off " + obs + " -o " + Path("q.json"))
          .exit_code,
      0);
  const auto q = nlohmann::json::parse(Read(Path("q.json")));
  EXPECT_FALSE(q["devices"][0]["parameters"]["rx_gain"].contains("sigma"));
  const RunResult bad = Run("fit --uncertainty maybe " + obs);
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("choose auto, on or off"), std::string::npos)
      << bad.err;
}

TEST_F(CliTest, HoldsPriorsAndAnchors) {
  const std::string obs = Path("obs.csv");
  ASSERT_EQ(Run("simulate calamari --seed 6 -o " + obs).exit_code, 0);
  ASSERT_EQ(Run("fit --unit cm --hold n3:tx_bias=1.5 --hold '*:rx_gain' " +
                obs + " -o " + Path("h.json"))
                .exit_code,
            0);
  const auto h = nlohmann::json::parse(Read(Path("h.json")));
  for (const auto& d : h["devices"]) {
    EXPECT_EQ(d["parameters"]["rx_gain"]["status"], "anchored");
    EXPECT_EQ(d["parameters"]["rx_gain"]["value"], 0.5);
    if (d["id"] == "n3") {
      EXPECT_EQ(d["parameters"]["tx_bias"]["value"], 1.5);
    }
  }
  EXPECT_EQ(h["gauge"]["components"][0]["directions"].size(), 0u);
  // A prior on one parameter kind of every device.
  ASSERT_EQ(Run("fit --unit cm --prior '*:tx_gain=0.45,0.05' " + obs + " -o " +
                Path("p.json"))
                .exit_code,
            0);
  const auto p = nlohmann::json::parse(Read(Path("p.json")));
  EXPECT_EQ(p["fit"]["priors"], 32);
  // Anchors: a fit's own parameters held → the same values, all anchored.
  ASSERT_EQ(Run("fit --unit cm " + obs + " -o " + Path("a.json")).exit_code, 0);
  ASSERT_EQ(Run("fit --unit cm --anchors " + Path("a.json") + " " + obs +
                " -o " + Path("b.json"))
                .exit_code,
            0);
  const auto a = nlohmann::json::parse(Read(Path("a.json")));
  const auto b = nlohmann::json::parse(Read(Path("b.json")));
  EXPECT_EQ(b["devices"][5]["parameters"]["rx_bias"]["status"], "anchored");
  EXPECT_EQ(b["devices"][5]["parameters"]["rx_bias"]["value"],
            a["devices"][5]["parameters"]["rx_bias"]["value"]);
  // A hold file with a bad value names file, line and column.
  const std::string holds = Write(
      "holds.csv", "device,parameter,value\nn1,tx_bias,0\nn2,rx_bias,x\n");
  const RunResult bad = Run("fit --unit cm --hold-file " + holds + " " + obs);
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("holds.csv:3:3"), std::string::npos) << bad.err;
  const RunResult unknown = Run("fit --hold n1:tx_offset=0 " + obs);
  EXPECT_EQ(unknown.exit_code, 2);
  EXPECT_NE(unknown.err.find("tx_bias"), std::string::npos) << unknown.err;
  const RunResult bad_prior = Run("fit --prior 'n1:tx_bias=0' " + obs);
  EXPECT_EQ(bad_prior.exit_code, 2);
  EXPECT_NE(bad_prior.err.find("MEAN,SIGMA"), std::string::npos)
      << bad_prior.err;
}

TEST_F(CliTest, AggregatedRepeatsGiveOneObservationPerPair) {
  const std::string obs = Path("obs.csv");
  ASSERT_EQ(Run("simulate calamari --seed 2 --repeats 4 -o " + obs).exit_code,
            0);
  ASSERT_EQ(
      Run("fit --unit cm --aggregate median " + obs + " -o " + Path("m.json"))
          .exit_code,
      0);
  const auto m = nlohmann::json::parse(Read(Path("m.json")));
  EXPECT_EQ(m["fit"]["observations"], 992);
  const std::string notes = m["fit"]["notes"].dump();
  EXPECT_NE(notes.find("3968 rows became 992 pair observations"),
            std::string::npos)
      << notes;
  const RunResult clash =
      Run("fit --aggregate mean --residuals " + Path("r.csv") + " " + obs);
  EXPECT_EQ(clash.exit_code, 2);
}

}  // namespace
