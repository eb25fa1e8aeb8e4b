// Progress on stderr: nothing on a non-terminal unless --progress, stage
// lines with it, nothing with --quiet; outputs are the same either way.
#include <gtest/gtest.h>

#include <string>

#include "testing/cli_fixture.h"

namespace macrocal {
namespace {

class ProgressCli : public testing::CliFixture {
 protected:
  // A simulated network of 40 devices (the simulator's own data).
  std::string Network() const {
    const std::string path = Path("net.csv");
    const testing::RunResult r = Run("simulate random --devices 40 -o " + path);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return path;
  }
};

TEST_F(ProgressCli, NothingOnANonTerminalWithoutTheFlag) {
  const std::string in = Network();
  const testing::RunResult r = Run("fit " + in + " -o " + Path("p.json"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err.find("macrocal: reading"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find('\r'), std::string::npos);
}

TEST_F(ProgressCli, StageLinesWithTheFlag) {
  const std::string in = Network();
  const testing::RunResult plain = Run("fit " + in + " -o " + Path("a.json"));
  const testing::RunResult r =
      Run("fit " + in + " --progress -o " + Path("b.json"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // Every stage is drawn when it starts; not a terminal: no '\r', one line
  // per drawing.
  for (const char* stage : {"macrocal: reading 0% ", "macrocal: reading 100% ",
                            "macrocal: assembling 0% ", "macrocal: solving ",
                            "macrocal: finishing "}) {
    EXPECT_NE(r.err.find(stage), std::string::npos) << stage << "\n" << r.err;
  }
  EXPECT_EQ(r.err.find('\r'), std::string::npos);
  EXPECT_NE(r.err.find(" s\n"), std::string::npos) << r.err;
  EXPECT_EQ(Read(Path("a.json")), Read(Path("b.json")));
  EXPECT_EQ(plain.out, r.out);
}

TEST_F(ProgressCli, QuietWins) {
  const std::string in = Network();
  const testing::RunResult r =
      Run("fit " + in + " --progress --quiet -o " + Path("p.json"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err.find("macrocal: reading"), std::string::npos) << r.err;
}

TEST_F(ProgressCli, ApplyAndCompareTakeTheFlags) {
  const std::string in = Network();
  ASSERT_EQ(Run("fit " + in + " -o " + Path("p.json")).exit_code, 0);
  const testing::RunResult applied =
      Run("apply --params " + Path("p.json") + " " + in + " --progress -o " +
          Path("c.csv"));
  ASSERT_EQ(applied.exit_code, 0) << applied.err;
  EXPECT_NE(applied.err.find("macrocal: reading 100% "), std::string::npos)
      << applied.err;
  const testing::RunResult compared =
      Run("compare " + in + " --folds 2 --progress");
  ASSERT_EQ(compared.exit_code, 0) << compared.err;
  EXPECT_NE(compared.err.find("macrocal: reading"), std::string::npos)
      << compared.err;
  const testing::RunResult quiet =
      Run("compare " + in + " --folds 2 --quiet --progress");
  EXPECT_EQ(quiet.err.find("macrocal: reading"), std::string::npos);
}

}  // namespace
}  // namespace macrocal
