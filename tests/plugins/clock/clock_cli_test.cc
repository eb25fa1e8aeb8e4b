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

// The table of a text report (from the header line on; the lines above it
// carry solver timings).
std::string Table(const std::string& report) {
  const size_t at = report.find("\nclock\t");
  return at == std::string::npos ? std::string() : report.substr(at);
}

TEST_F(ClockCli, UnixNanosecondTimesInEitherNotationGiveIdenticalResults) {
  // The reliability issue's reproducers (unixns.csv, unixns_sci.csv): the
  // same 19-digit times as digits and in exponent form. A double holds
  // them only to 256 ns.
  const std::string digits = Path("unixns.csv"), sci = Path("unixns_sci.csv");
  std::ofstream(digits) << "event,receiver,time\n"
                           "e1,a,1700000000000000000\n"
                           "e1,b,1700000000000000100\n"
                           "e2,a,1700000001000000000\n"
                           "e2,b,1700000001000000150\n"
                           "e3,a,1700000002000000000\n"
                           "e3,b,1700000002000000110\n";
  std::ofstream(sci) << "event,receiver,time\n"
                        "e1,a,1.700000000000000000e18\n"
                        "e1,b,1.700000000000000100e18\n"
                        "e2,a,1.700000001000000000e18\n"
                        "e2,b,1.700000001000000150e18\n"
                        "e3,a,1.700000002000000000e18\n"
                        "e3,b,1.700000002000000110e18\n";
  for (const char* gauge : {"sum-to-zero", "reference --reference a"}) {
    SCOPED_TRACE(gauge);
    const std::string flags = std::string("fit --model clock --gauge ") + gauge;
    CliRun a = Cli(flags + " " + digits, dir_.string());
    CliRun b = Cli(flags + " " + sci, dir_.string());
    ASSERT_EQ(a.code, 0) << a.err;
    ASSERT_EQ(b.code, 0) << b.err;
    ASSERT_FALSE(Table(a.out).empty()) << a.out;
    EXPECT_EQ(Table(a.out), Table(b.out));
    // Centres printed as the integers they are.
    EXPECT_NE(a.out.find("\t1700000001000000000\n"), std::string::npos)
        << a.out;
    EXPECT_NE(a.out.find("\t1700000001000000150\n"), std::string::npos)
        << a.out;
  }
  // b − a is 100, 150, 110 ns at 0, 1, 2 s: relative to a, b's offset at
  // its centre is −120 ns and its skew −0.005 ppm (slope 10 ns / 2 s).
  for (const std::string& file : {digits, sci}) {
    CliRun r = Cli("fit --model clock --gauge reference --reference a -o " +
                       Path("p.json") + " " + file,
                   dir_.string());
    ASSERT_EQ(r.code, 0) << r.err;
    const std::string text = Slurp(Path("p.json"));
    EXPECT_NE(text.find("\"centre\": 1700000001000000150"), std::string::npos)
        << text;
    const auto j = nlohmann::json::parse(text);
    ASSERT_EQ(j["clocks"].size(), 2u);
    const auto& b = j["clocks"][1];
    EXPECT_EQ(b["clock"], "b");
    EXPECT_EQ(b["centre"].get<int64_t>(), 1700000001000000150);
    EXPECT_NEAR(b["offset"]["value"].get<double>(), -120, 1e-6);
    EXPECT_NEAR(b["skew"]["value"].get<double>(), -0.005, 1e-9);
  }
}

TEST_F(ClockCli, TimesBeyondInt64AreRefusedWithTheirPosition) {
  const std::string csv = Path("big.csv");
  std::ofstream(csv) << "event,receiver,time\ne1,a,1\ne1,b,9.3e18\n";
  CliRun r = Cli("fit --model clock " + csv, dir_.string());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find(csv + ":3:3"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("out of range"), std::string::npos) << r.err;
}

TEST_F(ClockCli, HoldsAndPriorsAreRefusedNotIgnored) {
  // Ignored, a hold would be reported with another value than the one held.
  const std::string csv = Path("clk.csv");
  ASSERT_EQ(Cli("simulate clock --seed 7 --clocks 4 --broadcasters 1 "
                "--events 10 -o " +
                    csv,
                dir_.string())
                .code,
            0);
  for (const char* flag : {"--hold c1:skew=0", "--prior c1:offset=0,1",
                           "--aggregate median", "--uncertainty off"}) {
    CliRun r = Cli(std::string("fit --model clock ") + flag + " " + csv,
                   dir_.string());
    EXPECT_EQ(r.code, 2) << flag;
    EXPECT_NE(r.err.find("not available for --model clock"), std::string::npos)
        << flag << ": " << r.err;
  }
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
