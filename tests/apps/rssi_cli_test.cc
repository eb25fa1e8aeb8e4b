// The macrocal program with the rssi model: fit reports residuals in dB,
// apply turns readings into distances, compare runs every method, model
// options come through --option, and bad input is an error with its place.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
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

class RssiCliTest : public macrocal::testing::CliFixture {
 protected:
  // Noise-free readings of 6 nodes on a 3 × 2 grid (2 m pitch, plus a small
  // offset so that distances differ), η = 2.2.
  std::string NoiseFree() const {
    std::ostringstream s;
    s.precision(17);
    s << "transmitter,receiver,measured,truth\n";
    const double p[6] = {-40, -42, -38.5, -41, -39, -43};
    const double g[6] = {0, 1.5, -2, 0.5, -1, 2};
    for (int t = 0; t < 6; ++t) {
      for (int r = 0; r < 6; ++r) {
        if (t == r) continue;
        const double dx = 2.0 * (t % 3 - r % 3) + 0.1 * (t - r);
        const double dy = 2.0 * (t / 3 - r / 3) + 0.07 * t * r;
        const double d = std::hypot(dx, dy);
        s << "n" << t << ",n" << r << "," << p[t] + g[r] - 22.0 * std::log10(d)
          << "," << d << "\n";
      }
    }
    return Write("rss.csv", s.str());
  }
};

TEST_F(RssiCliTest, FitApplyCompare) {
  const std::string in = NoiseFree();
  RunResult r = Run("fit --model rssi " + in);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("model rssi"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("[tx_power + c, rx_gain - c]"), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find(" dB\n"), std::string::npos) << r.out;  // residual unit
  EXPECT_NE(r.out.find("exponent [1]"), std::string::npos) << r.out;
  // One exponent for the network (default exponent=global): 6·2 + 1 − 1.
  EXPECT_NE(r.out.find("fit: 12 unknowns"), std::string::npos) << r.out;

  const std::string params = Path("params.json");
  r = Run("fit --model rssi " + in + " -o " + params);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(Read(params));
  EXPECT_EQ(j["model"]["name"], "rssi");
  EXPECT_EQ(j["model"]["options"]["exponent"], "global");
  EXPECT_EQ(j["fit"]["residual_unit"], "dB");
  EXPECT_LT(j["fit"]["rms_residual"].get<double>(), 1e-9);

  // apply: the calibrated column is the distance estimate, here exact.
  const std::string out = Path("calibrated.csv");
  r = Run("apply --params " + params + " " + in + " -o " + out);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::istringstream lines(Read(out));
  std::string line;
  std::getline(lines, line);
  EXPECT_EQ(line, "transmitter,receiver,measured,truth,calibrated");
  int rows = 0;
  while (std::getline(lines, line)) {
    const auto c3 = line.rfind(',');
    const auto c2 = line.rfind(',', c3 - 1);
    const double truth = std::stod(line.substr(c2 + 1, c3 - c2 - 1));
    const double calibrated = std::stod(line.substr(c3 + 1));
    EXPECT_NEAR(calibrated / truth, 1.0, 1e-9) << line;
    ++rows;
  }
  EXPECT_EQ(rows, 30);

  // compare, both outputs; iterative needs η per receiver.
  r = Run("compare --model rssi --option exponent=receiver --folds 0 " + in);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* m : {"none", "uniform", "iterative", "mean", "joint"}) {
    EXPECT_NE(r.out.find(std::string("\n") + m + " "), std::string::npos)
        << m << " in " << r.out;
  }
  EXPECT_EQ(r.out.find("failed"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("RMSE and max err in m."), std::string::npos);
  r =
      Run("compare --model rssi --option output=rss --methods joint "
          "--format json " +
          in);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json c = nlohmann::json::parse(r.out);
  EXPECT_EQ(c["unit"], "dBm");
  EXPECT_LT(c["methods"]["joint"]["train"]["rmse"].get<double>(), 1e-9);
}

TEST_F(RssiCliTest, BadInputAndOptions) {
  const std::string in =
      Write("bad.csv",
            "transmitter,receiver,measured,truth\na,b,-50,1.5\n"
            "b,a,-51,0\n");
  RunResult r = Run("fit --model rssi " + in);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find(in + ":3:4 (truth)"), std::string::npos) << r.err;
  r = Run("fit --model rssi --option exponent=sometimes " + NoiseFree());
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("option 'exponent' must be one of global, receiver, "
                       "fixed, got 'sometimes'"),
            std::string::npos)
      << r.err;
  const std::string no_truth =
      Write("nt.csv", "transmitter,receiver,measured\na,b,-50\nb,a,-51\n");
  r = Run("fit --model rssi " + no_truth);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("truth"), std::string::npos) << r.err;
}

}  // namespace
