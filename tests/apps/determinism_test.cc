// Outputs are byte-identical run to run: the same command on the same input
// writes the same bytes (parameter files carry no timings; the text report
// does, and is not compared).
#include <gtest/gtest.h>

#include <string>

#include "testing/cli_fixture.h"

namespace macrocal {
namespace {

class DeterminismTest : public testing::CliFixture {
 protected:
  // Runs `args` twice, {out} replaced by two different files, and expects
  // both runs to succeed and write the same bytes.
  void ExpectIdentical(const std::string& args, const std::string& name) {
    std::string bytes[2];
    for (int run = 0; run < 2; ++run) {
      const std::string out = Path(std::to_string(run) + "-" + name);
      std::string command = args;
      command.replace(command.find("{out}"), 5, out);
      const testing::RunResult r = Run(command);
      ASSERT_EQ(r.exit_code, 0) << command << "\n" << r.err;
      bytes[run] = Read(out);
    }
    EXPECT_FALSE(bytes[0].empty()) << args;
    EXPECT_EQ(bytes[0], bytes[1]) << args;
  }
};

TEST_F(DeterminismTest, EveryWrittenFileIsTheSameRunToRun) {
  ASSERT_EQ(Run("simulate random --devices 300 --seed 4 -o " + Path("r.csv"))
                .exit_code,
            0);
  ASSERT_EQ(Run("simulate clock --seed 2 -o " + Path("c.csv")).exit_code, 0);
  const std::string r = Path("r.csv"), c = Path("c.csv");
  ExpectIdentical("simulate random --devices 300 --seed 4 -o {out}", "s.csv");
  ExpectIdentical("fit " + r + " -o {out}", "p.json");
  ExpectIdentical("fit " + r + " -o {out}", "p.csv");
  ExpectIdentical("fit --loss huber " + r + " --residuals {out} -o /dev/null",
                  "res.csv");
  ExpectIdentical("fit --method iterative --gauge reference " + r + " -o {out}",
                  "it.json");
  ExpectIdentical("compare --format json " + r + " -o {out}", "cmp.json");
  ExpectIdentical("fit --model clock " + c + " -o {out}", "clock.json");
  ExpectIdentical("compare --model clock --format json " + c + " -o {out}",
                  "clock-cmp.json");
  ASSERT_EQ(Run("fit " + r + " -o " + Path("p.json")).exit_code, 0);
  ExpectIdentical("apply --params " + Path("p.json") + " " + r + " -o {out}",
                  "cal.csv");
}

}  // namespace
}  // namespace macrocal
