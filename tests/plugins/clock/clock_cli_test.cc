// The clock paths of the macrocal program: simulate → fit → compare, and
// bad input reported with file:line:column and exit code 2.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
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
  EXPECT_EQ(truth["devices"].size(), 10u);
  CliRun f =
      Cli("fit --model clock --method joint -o " + Path("p.json") + " " + csv,
          dir_.string());
  ASSERT_EQ(f.code, 0) << f.err;
  const auto j = nlohmann::json::parse(Slurp(Path("p.json")));
  EXPECT_EQ(j["format"], "macrocal-parameters");
  EXPECT_EQ(j["method"], "joint");
  EXPECT_EQ(j["gauge"]["policy"], "sum-to-zero");
  ASSERT_EQ(j["devices"].size(), 10u);
  EXPECT_EQ(j["devices"][0]["parameters"]["skew"]["unit"], "ppm");
  EXPECT_EQ(j["devices"][0]["parameters"]["offset"]["unit"], "ns");
  EXPECT_EQ(j["model"]["options"]["centres"].size(), 10u);
  // The same parameters apply to the receptions: every time corrected.
  CliRun a = Cli("apply --params " + Path("p.json") + " -o " +
                     Path("corrected.csv") + " " + csv,
                 dir_.string());
  ASSERT_EQ(a.code, 0) << a.err;
  const std::string corrected = Slurp(Path("corrected.csv"));
  EXPECT_EQ(corrected.substr(0, corrected.find('\n')),
            "event,receiver,time,truth,calibrated");
  CliRun t =
      Cli("fit --model clock --method reference --gauge reference "
          "--reference c3 " +
              csv,
          dir_.string());
  ASSERT_EQ(t.code, 0) << t.err;
  EXPECT_NE(t.out.find("skew[c3] = 0"), std::string::npos) << t.out;
  CliRun c = Cli("compare --model clock --format json " + csv, dir_.string());
  ASSERT_EQ(c.code, 0) << c.err;
  const auto cj = nlohmann::json::parse(c.out);
  EXPECT_EQ(cj["kind"], "events");
  EXPECT_LE(
      cj["methods"]["joint"]["heldout"]["rmse"].get<double>(),
      cj["methods"]["reference"]["heldout"]["rmse"].get<double>() * 1.0001);
  CliRun blocked =
      Cli("compare --model clock --folds blocked " + csv, dir_.string());
  ASSERT_EQ(blocked.code, 0) << blocked.err;
  EXPECT_NE(blocked.out.find("contiguous blocks"), std::string::npos)
      << blocked.out;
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
    EXPECT_NE(text.find("\"b\": 1700000001000000150"), std::string::npos)
        << text;
    const auto j = nlohmann::json::parse(text);
    ASSERT_EQ(j["devices"].size(), 2u);
    const auto& b = j["devices"][1];
    EXPECT_EQ(b["id"], "b");
    EXPECT_EQ(j["model"]["options"]["centres"]["b"].get<int64_t>(),
              1700000001000000150);
    EXPECT_NEAR(b["parameters"]["offset"]["value"].get<double>(), -120, 1e-6);
    EXPECT_NEAR(b["parameters"]["skew"]["value"].get<double>(), -0.005, 1e-9);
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

TEST_F(ClockCli, HoldsAndPriorsReachClocksThroughTheCore) {
  const std::string csv = Path("clk.csv");
  ASSERT_EQ(Cli("simulate clock --seed 7 --clocks 4 --broadcasters 1 "
                "--events 10 -o " +
                    csv,
                dir_.string())
                .code,
            0);
  CliRun h =
      Cli("fit --model clock --hold c1:skew=2 -o " + Path("h.json") + " " + csv,
          dir_.string());
  ASSERT_EQ(h.code, 0) << h.err;
  const auto j = nlohmann::json::parse(Slurp(Path("h.json")));
  for (const auto& d : j["devices"]) {
    if (d["id"] != "c1") continue;
    EXPECT_EQ(d["parameters"]["skew"]["value"].get<double>(), 2.0);
    EXPECT_EQ(d["parameters"]["skew"]["status"], "anchored");
  }
  CliRun p =
      Cli("fit --model clock --prior c1:offset=0,1 " + csv, dir_.string());
  EXPECT_EQ(p.code, 0) << p.err;
  // Aggregation of repeated pairs means nothing for events: refused.
  CliRun a = Cli("fit --model clock --aggregate median " + csv, dir_.string());
  EXPECT_EQ(a.code, 2);
  EXPECT_NE(a.err.find("reads events"), std::string::npos) << a.err;
}

TEST_F(ClockCli, TheSimulatorsTruthAppliedGivesTheTrueTimes) {
  // The truth is a parameter file like a fit's: applied to the receptions
  // it gives every reception's true time, up to the jitter.
  const std::string csv = Path("clk.csv"), truth = Path("truth.json");
  ASSERT_EQ(Cli("simulate clock --seed 2 --clocks 6 --broadcasters 1 "
                "--events 10 --jitter 10 -o " +
                    csv + " --truth-params " + truth,
                dir_.string())
                .code,
            0);
  CliRun a = Cli("apply --params " + truth + " -o " + Path("t.csv") + " " + csv,
                 dir_.string());
  ASSERT_EQ(a.code, 0) << a.err;
  std::istringstream lines(Slurp(Path("t.csv")));
  std::string line;
  std::getline(lines, line);
  ASSERT_EQ(line, "event,receiver,time,truth,calibrated");
  int rows = 0;
  while (std::getline(lines, line)) {
    const size_t c = line.rfind(','), b = line.rfind(',', c - 1);
    const long double truth_ns = std::stold(line.substr(b + 1, c - b - 1));
    const long double calibrated = std::stold(line.substr(c + 1));
    EXPECT_LT(std::abs(static_cast<double>(calibrated - truth_ns)), 60) << line;
    ++rows;
  }
  EXPECT_EQ(rows, 60);
}

TEST_F(ClockCli, BadInputNamesFileLineColumnAndExitsTwo) {
  const std::string csv = Path("bad.csv");
  std::ofstream(csv) << "event,receiver,time\ne1,a,100.5\ne1,b,1e5x\n";
  CliRun r = Cli("fit --model clock " + csv, dir_.string());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find(csv + ":3:3"), std::string::npos) << r.err;
  CliRun m = Cli("fit --model clock --method iterative " + csv, dir_.string());
  EXPECT_EQ(m.code, 2);
  EXPECT_NE(m.err.find("not available for model 'clock'"), std::string::npos)
      << m.err;
  CliRun o = Cli("fit --model clock --option unit=h " + csv, dir_.string());
  EXPECT_EQ(o.code, 2);
  EXPECT_NE(o.err.find("must be one of ns, s"), std::string::npos) << o.err;
}

}  // namespace
