// The clock paths of the macrocal program: simulate → fit → compare, and
// bad input reported with file:line:column and exit code 2.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

namespace {

struct CliRun {
  int code;
  std::string out, err;
};

std::string Slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

CliRun Cli(const std::string& args, const std::string& dir) {
  const std::string out = dir + "/stdout", err = dir + "/stderr";
  const std::string cmd =
      std::string(MACROCAL_CLI) + " " + args + " > " + out + " 2> " + err;
  const int status = std::system(cmd.c_str());
  return {WEXITSTATUS(status), Slurp(out), Slurp(err)};
}

class ClockCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("macrocal_clock_cli_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string Path(const std::string& name) const {
    return (dir_ / name).string();
  }
  std::filesystem::path dir_;
};

TEST_F(ClockCli, SimulateFitCompare) {
  const std::string csv = Path("clk.csv");
  CliRun s =
      Cli("simulate clock --seed 7 --clocks 10 --broadcasters 2 "
          "--events 30 -o " +
              csv + " --truth-params " + Path("truth.json"),
          dir_.string());
  ASSERT_EQ(s.code, 0) << s.err;
  const auto truth = nlohmann::json::parse(Slurp(Path("truth.json")));
  EXPECT_EQ(truth["clocks"].size(), 10u);
  CliRun f =
      Cli("fit --model clock --method joint -o " + Path("p.json") + " " + csv,
          dir_.string());
  ASSERT_EQ(f.code, 0) << f.err;
  const auto j = nlohmann::json::parse(Slurp(Path("p.json")));
  EXPECT_EQ(j["strategy"], "joint");
  EXPECT_EQ(j["gauge"], "sum-to-zero");
  EXPECT_EQ(j["clocks"].size(), 10u);
  EXPECT_EQ(j["clocks"][0]["skew"]["unit"], "ppm");
  EXPECT_EQ(j["clocks"][0]["offset"]["unit"], "ns");
  CliRun t =
      Cli("fit --model clock --method reference --gauge reference "
          "--reference c3 " +
              csv,
          dir_.string());
  ASSERT_EQ(t.code, 0) << t.err;
  EXPECT_NE(t.out.find("reference c3"), std::string::npos) << t.out;
  EXPECT_NE(t.out.find("skew[c3] = 0"), std::string::npos) << t.out;
  CliRun c = Cli("compare --model clock --format json " + csv, dir_.string());
  ASSERT_EQ(c.code, 0) << c.err;
  const auto cj = nlohmann::json::parse(c.out);
  EXPECT_LE(
      cj["strategies"]["joint"]["heldout"]["rms"].get<double>(),
      cj["strategies"]["reference"]["heldout"]["rms"].get<double>() * 1.0001);
}

TEST_F(ClockCli, BadInputNamesFileLineColumnAndExitsTwo) {
  const std::string csv = Path("bad.csv");
  std::ofstream(csv) << "event,receiver,time\ne1,a,100.5\ne1,b,1e5x\n";
  CliRun r = Cli("fit --model clock " + csv, dir_.string());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find(csv + ":3:3"), std::string::npos) << r.err;
  CliRun m = Cli("fit --model clock --method iterative " + csv, dir_.string());
  EXPECT_EQ(m.code, 2);
  EXPECT_NE(m.err.find("unknown clock strategy"), std::string::npos) << m.err;
  CliRun o = Cli("fit --model clock --option unit=h " + csv, dir_.string());
  EXPECT_EQ(o.code, 2);
  EXPECT_NE(o.err.find("unit must be ns or s"), std::string::npos) << o.err;
}

}  // namespace
