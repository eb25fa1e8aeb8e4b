// The help a user expects: an unknown command named (with a did-you-mean),
// --help listing every model, method, option and layout of the registry,
// --help-all, the manual page (rendered by groff without warnings when
// groff is there), bash completion (sourced in bash, checked through
// compgen), and the program version in the JSON outputs.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "testing/cli_fixture.h"

namespace {

using macrocal::testing::RunResult;

class HelpCliTest : public macrocal::testing::CliFixture {
 protected:
  // Runs a shell command line in the scratch folder.
  RunResult Shell(const std::string& script) const {
    Write("script.sh", script);
    const std::string out = Path("sh.out"), err = Path("sh.err");
    const std::string cmd = "cd " + dir_.string() + " && bash " +
                            Path("script.sh") + " > " + out + " 2> " + err;
    const int status = std::system(cmd.c_str());
    return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, Read(out), Read(err)};
  }
  // What completing `words` (the last one being completed) offers.
  std::string Complete(const std::string& words) const {
    RunResult r =
        Shell("source " + Path("macrocal.bash") + "\nCOMP_WORDS=(" + words +
              ")\nCOMP_CWORD=$(( ${#COMP_WORDS[@]} - 1 ))\n"
              "_macrocal\necho \"${COMPREPLY[*]}\"\n");
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return r.out.substr(0, r.out.find('\n'));
  }
};

TEST_F(HelpCliTest, AnUnknownCommandIsNamedWithTheNearestOne) {
  RunResult r = Run("fitt obs.csv");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("macrocal: unknown command 'fitt'; commands: simulate, "
                       "fit, apply, compare, faults, models, report, man, "
                       "completion "
                       "(did you mean 'fit'?)"),
            std::string::npos)
      << r.err;
  RunResult far = Run("calibrate obs.csv");
  EXPECT_EQ(far.exit_code, 2);
  EXPECT_NE(far.err.find("unknown command 'calibrate'"), std::string::npos);
  EXPECT_EQ(far.err.find("did you mean"), std::string::npos) << far.err;
}

TEST_F(HelpCliTest, HelpListsEveryModelMethodOptionAndLayout) {
  RunResult top = Run("--help");
  EXPECT_EQ(top.exit_code, 0);
  for (const char* word :
       {"Models: clock, rssi, temperature, tof, tof-full", "tof: methods joint",
        "clock: methods", "Simulator layouts: array, calamari, clock, grid",
        "--help-all", "macrocal man", "completion bash"}) {
    EXPECT_NE(top.out.find(word), std::string::npos) << word << "\n" << top.out;
  }
  RunResult fit = Run("fit --help");
  EXPECT_EQ(fit.exit_code, 0);
  for (const char* word :
       {"--where", "tof (pairs)", "tof-full (pairs)", "rssi (pairs)",
        "clock (events)", "temperature (events)", "methods: joint, none",
        "--tie-tx-rx", "--units", "dw1000", "--exponent", "--time-column"}) {
    EXPECT_NE(fit.out.find(word), std::string::npos) << word << "\n" << fit.out;
  }
  RunResult simulate = Run("simulate --help");
  EXPECT_NE(simulate.out.find("calamari (model tof)"), std::string::npos)
      << simulate.out;
  RunResult all = Run("--help-all");
  EXPECT_EQ(all.exit_code, 0);
  for (const char* word :
       {"Usage: ", " fit [OPTIONS] input", " apply [OPTIONS]", " compare ",
        " faults ", " models ", " simulate ", " man", " completion"}) {
    EXPECT_NE(all.out.find(word), std::string::npos) << word;
  }
}

TEST_F(HelpCliTest, TheManualPageRenders) {
  RunResult man = Run("man");
  ASSERT_EQ(man.exit_code, 0) << man.err;
  EXPECT_EQ(man.out.rfind(".TH MACROCAL 1 ", 0), 0u);
  for (const char* section :
       {"\n.SH NAME\n", "\n.SH SYNOPSIS\n", "\n.SH COMMANDS\n",
        "\n.SS \"macrocal fit\"\n", "\n.SH MODELS\n", "\n.SS \"tof\"\n",
        "\n.SH SIMULATOR LAYOUTS\n", "\n.SH EXIT STATUS\n"}) {
    EXPECT_NE(man.out.find(section), std::string::npos) << section;
  }
  // Well formed: every line is a request or text, no raw non-ASCII byte.
  for (unsigned char c : man.out) EXPECT_LT(c, 0x80);
  Write("macrocal.1", man.out);
  if (std::system("command -v groff > /dev/null 2>&1") != 0) {
    GTEST_SKIP() << "groff not installed: rendering not checked";
  }
  RunResult render =
      Shell("groff -man -Tutf8 -ww -z macrocal.1 2>&1; echo \"rc=$?\"\n");
  EXPECT_EQ(render.out, "rc=0\n") << render.out;
}

TEST_F(HelpCliTest, BashCompletionCompletesCommandsModelsAndFlags) {
  RunResult script = Run("completion bash -o " + Path("ignored"));
  // `completion` takes no -o: an error, exit 2.
  EXPECT_EQ(script.exit_code, 2);
  script = Run("completion bash");
  ASSERT_EQ(script.exit_code, 0) << script.err;
  Write("macrocal.bash", script.out);
  if (std::system("command -v bash > /dev/null 2>&1") != 0) {
    GTEST_SKIP() << "bash not installed";
  }
  EXPECT_EQ(Complete("macrocal fi"), "fit");
  EXPECT_EQ(Complete("macrocal fit --model ''"),
            "clock rssi temperature tof tof-full");
  EXPECT_EQ(Complete("macrocal fit --model t"), "temperature tof tof-full");
  EXPECT_EQ(Complete("macrocal simulate ca"), "calamari");
  EXPECT_EQ(Complete("macrocal fit --units ''"), "distance dw1000");
  EXPECT_EQ(Complete("macrocal fit --wh"), "--where");
  EXPECT_EQ(Complete("macrocal apply --col"), "--column");
  EXPECT_EQ(Complete("macrocal fit --loss h"), "huber");
}

TEST_F(HelpCliTest, EveryJsonOutputCarriesTheVersion) {
  RunResult version = Run("--version");
  ASSERT_EQ(version.exit_code, 0);
  // "macrocal X.Y.Z"
  const std::string v = version.out.substr(9, version.out.find('\n') - 9);
  ASSERT_FALSE(v.empty());
  ASSERT_EQ(Run("simulate calamari --seed 3 -o " + Path("obs.csv") +
                " --truth-params " + Path("truth.json"))
                .exit_code,
            0);
  ASSERT_EQ(Run("fit --unit cm " + Path("obs.csv") + " -o " + Path("p.json"))
                .exit_code,
            0);
  ASSERT_EQ(Run("compare --unit cm --folds 0 --format json " + Path("obs.csv") +
                " -o " + Path("c.json"))
                .exit_code,
            0);
  ASSERT_EQ(Run("faults --unit cm --format json " + Path("obs.csv") + " -o " +
                Path("f.json"))
                .exit_code,
            0);
  RunResult models = Run("models --format json");
  ASSERT_EQ(models.exit_code, 0);
  Write("m.json", models.out);
  for (const char* file :
       {"truth.json", "p.json", "c.json", "f.json", "m.json"}) {
    const auto j = nlohmann::json::parse(Read(Path(file)));
    EXPECT_EQ(j["macrocal_version"], v) << file;
  }
  // CSV outputs stay plain tables (docs/cli.md): a header first.
  EXPECT_EQ(Read(Path("obs.csv")).rfind("transmitter,receiver,", 0), 0u);
}

}  // namespace
