// --where COLUMN=VALUE on fit, apply, compare and faults: the rows kept are
// exactly those where every condition holds, so a run on a mixed file with
// --where gives what a run on the selected rows alone gives.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "testing/cli_fixture.h"

namespace {

using macrocal::testing::RunResult;

class WhereCliTest : public macrocal::testing::CliFixture {
 protected:
  // The bundled testbed with a column `session`: its rows as session "a"
  // (channel 1), and the same rows with a tripled range as session "b"
  // (channel 2), interleaved. selected.csv holds the rows of session a.
  void SetUp() override {
    CliFixture::SetUp();
    std::ifstream in(std::string(MACROCAL_SOURCE_DIR) +
                     "/examples/calamari/calamari-seed5.csv");
    std::string line;
    std::getline(in, line);
    std::string mixed = line + ",session,channel\n";
    std::string selected = mixed;
    while (std::getline(in, line)) {
      selected += line + ",a,1\n";
      mixed += line + ",a,1\n";
      // transmitter,receiver,measured,...: triple the measured range.
      std::stringstream fields(line);
      std::string t, r, m, rest;
      std::getline(fields, t, ',');
      std::getline(fields, r, ',');
      std::getline(fields, m, ',');
      std::getline(fields, rest);
      mixed += t + "," + r + "," + std::to_string(3 * std::stod(m)) + "," +
               rest + ",b,2.0\n";
    }
    mixed_ = Write("mixed.csv", mixed);
    selected_ = Write("selected.csv", selected);
  }
  std::string mixed_, selected_;
};

TEST_F(WhereCliTest, FitOfTheRowsKeptEqualsAFitOfThoseRowsAlone) {
  RunResult a = Run("fit --model tof --unit cm " + selected_ + " -o " +
                    Path("a.csv") + " --format csv");
  ASSERT_EQ(a.exit_code, 0) << a.err;
  RunResult w = Run("fit --model tof --unit cm " + mixed_ +
                    " --where session=a -o " + Path("w.csv") + " --format csv");
  ASSERT_EQ(w.exit_code, 0) << w.err;
  EXPECT_EQ(Read(Path("w.csv")), Read(Path("a.csv")));
  // Numbers compare as numbers: channel=1.0 selects "1", channel=2 "2.0".
  RunResult n = Run("fit --model tof --unit cm " + mixed_ +
                    " --where channel=1.0 --where session=a -o " +
                    Path("n.csv") + " --format csv");
  ASSERT_EQ(n.exit_code, 0) << n.err;
  EXPECT_EQ(Read(Path("n.csv")), Read(Path("a.csv")));
  // The text report says how many rows the conditions kept.
  RunResult text = Run("fit --model tof --unit cm " + mixed_ +
                       " --where session=b --where channel=2");
  ASSERT_EQ(text.exit_code, 0) << text.err;
  EXPECT_NE(text.out.find("rows: 992 of 1984 input rows have session=b, "
                          "channel=2\n"),
            std::string::npos)
      << text.out;
  // Contradictory conditions keep nothing: said, exit 2.
  RunResult none = Run("fit --model tof --unit cm " + mixed_ +
                       " --where session=a --where channel=2");
  EXPECT_EQ(none.exit_code, 2);
  EXPECT_NE(none.err.find(mixed_ + ": no row has session=a, channel=2 (1984 "
                                   "rows read)"),
            std::string::npos)
      << none.err;
}

TEST_F(WhereCliTest, OtherInputErrorsAreNotHiddenByWhere) {
  // A model column the file lacks is named, not "no row has ...".
  const std::string no_truth = Write("no-truth.csv",
                                     "transmitter,receiver,measured,session\n"
                                     "n0,n1,3,a\n");
  RunResult missing = Run("fit --model tof " + no_truth + " --where session=b");
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_NE(missing.err.find("truth"), std::string::npos) << missing.err;
  EXPECT_EQ(missing.err.find("no row has"), std::string::npos) << missing.err;
  // A malformed line before the first row kept keeps its line number.
  const std::string bad = Write("bad.csv",
                                "transmitter,receiver,measured,truth,session\n"
                                "n0,n1,3,1,a\n\"n1,n2,3,1,a\nn1,n2,4,1,b\n");
  RunResult malformed = Run("fit --model tof " + bad + " --where session=b");
  EXPECT_EQ(malformed.exit_code, 2);
  EXPECT_NE(malformed.err.find(bad + ":3"), std::string::npos) << malformed.err;
  EXPECT_EQ(malformed.err.find("no row has"), std::string::npos)
      << malformed.err;
}

TEST_F(WhereCliTest, AMissingColumnIsAnErrorNamingFileAndColumn) {
  for (const std::string& command :
       {std::string("fit --model tof"), std::string("compare --model tof"),
        std::string("faults --model tof")}) {
    RunResult r =
        Run(command + " " + mixed_ + " --where sesion=a -o " + Path("o"));
    EXPECT_EQ(r.exit_code, 2) << command;
    EXPECT_NE(r.err.find(mixed_ + ": --where sesion=a: no column 'sesion' "
                                  "(columns: transmitter, receiver"),
              std::string::npos)
        << command << ": " << r.err;
    EXPECT_FALSE(std::filesystem::exists(Path("o")));
  }
  RunResult bad = Run("fit --model tof " + mixed_ + " --where session");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("expected COLUMN=VALUE"), std::string::npos)
      << bad.err;
}

TEST_F(WhereCliTest, ApplyCompareAndFaultsUseTheRowsKept) {
  ASSERT_EQ(
      Run("fit --model tof --unit cm " + selected_ + " -o " + Path("p.json"))
          .exit_code,
      0);
  RunResult a = Run("apply --params " + Path("p.json") + " " + selected_ +
                    " -o " + Path("a.csv"));
  ASSERT_EQ(a.exit_code, 0) << a.err;
  RunResult w = Run("apply --params " + Path("p.json") + " " + mixed_ +
                    " --where session=a -o " + Path("w.csv"));
  ASSERT_EQ(w.exit_code, 0) << w.err;
  EXPECT_EQ(Read(Path("w.csv")), Read(Path("a.csv")));

  RunResult ca = Run("compare --model tof --unit cm --format json " +
                     selected_ + " -o " + Path("ca.json"));
  ASSERT_EQ(ca.exit_code, 0) << ca.err;
  RunResult cw = Run("compare --model tof --unit cm --format json " + mixed_ +
                     " --where session=a -o " + Path("cw.json"));
  ASSERT_EQ(cw.exit_code, 0) << cw.err;
  std::string ja = Read(Path("ca.json")), jw = Read(Path("cw.json"));
  // The input's name differs; everything after it is the same.
  ASSERT_NE(ja.find("\"model\""), std::string::npos);
  EXPECT_EQ(jw.substr(jw.find("\"model\"")), ja.substr(ja.find("\"model\"")));

  RunResult fa = Run("faults --model tof --unit cm --format json " + selected_ +
                     " -o " + Path("fa.json"));
  ASSERT_EQ(fa.exit_code, 0) << fa.err;
  RunResult fw = Run("faults --model tof --unit cm --format json " + mixed_ +
                     " --where session=a -o " + Path("fw.json"));
  ASSERT_EQ(fw.exit_code, 0) << fw.err;
  // The same global test (lines of flagged readings are the files' own).
  const auto ga = nlohmann::json::parse(Read(Path("fa.json")))["global"];
  const auto gw = nlohmann::json::parse(Read(Path("fw.json")))["global"];
  EXPECT_EQ(gw, ga);
  EXPECT_FALSE(ga.is_null());
}

}  // namespace
