// SIGINT and SIGTERM while macrocal writes an output: the temporary file is
// removed, the old output stays, and the process dies of the signal.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <string>
#include <thread>

#include "testing/cli_fixture.h"

namespace macrocal {
namespace {

class SignalCli : public testing::CliFixture {
 protected:
  // Starts `macrocal simulate` writing a large output (85 MB: the write
  // takes a good part of a second) to `path`, with default dispositions.
  pid_t StartLargeWrite(const std::string& path) const {
    const pid_t pid = ::fork();
    if (pid == 0) {
      ::signal(SIGINT, SIG_DFL);
      ::signal(SIGTERM, SIG_DFL);
      const int null = ::open("/dev/null", O_RDWR);
      ::dup2(null, 0);
      ::dup2(null, 1);
      ::dup2(null, 2);
      ::execl(MACROCAL_CLI, MACROCAL_CLI, "simulate", "random", "--devices",
              "50000", "-o", path.c_str(), static_cast<char*>(nullptr));
      ::_exit(127);
    }
    return pid;
  }
  // Whether a temporary of process `pid` is in the scratch folder.
  bool TemporaryOf(pid_t pid) const {
    const std::string mark = ".big.csv.tmp." + std::to_string(pid) + ".";
    std::error_code error;
    for (const auto& entry : std::filesystem::directory_iterator(dir_, error)) {
      if (entry.path().filename().string().rfind(mark, 0) == 0) return true;
    }
    return false;
  }
  size_t Entries() const {
    size_t n = 0;
    for (const auto& entry : std::filesystem::directory_iterator(dir_)) {
      (void)entry;
      ++n;
    }
    return n;
  }

  void ExpectOldOutputKeptOn(int signal_number) const {
    const std::string path = Write("big.csv", "old\n");
    bool caught = false;
    // The signal may land after the rename on a very slow machine; then the
    // new output is complete and the attempt is repeated.
    for (int attempt = 0; attempt < 5 && !caught; ++attempt) {
      const pid_t pid = StartLargeWrite(path);
      ASSERT_GT(pid, 0);
      int status = 0;
      bool signalled = false;
      const auto deadline =
          std::chrono::steady_clock::now() + std::chrono::seconds(120);
      while (::waitpid(pid, &status, WNOHANG) == 0) {
        if (!signalled && TemporaryOf(pid)) {
          ASSERT_EQ(::kill(pid, signal_number), 0);
          signalled = true;
        }
        if (std::chrono::steady_clock::now() > deadline) {
          ::kill(pid, SIGKILL);
          ::waitpid(pid, &status, 0);
          FAIL() << "macrocal simulate did not end";
        }
        std::this_thread::sleep_for(std::chrono::microseconds(200));
      }
      EXPECT_FALSE(TemporaryOf(pid)) << "temporary left behind";
      if (WIFSIGNALED(status)) {
        ASSERT_TRUE(signalled);
        EXPECT_EQ(WTERMSIG(status), signal_number);
        caught = Read(path) == "old\n";
        EXPECT_TRUE(caught || Read(path).size() > 1000000)
            << "neither the old nor the new output";
      } else {
        ASSERT_TRUE(WIFEXITED(status));
        EXPECT_EQ(WEXITSTATUS(status), 0);
        EXPECT_GT(Read(path).size(), 1000000u);
        Write("big.csv", "old\n");
      }
      EXPECT_EQ(Entries(), 1u);  // big.csv and nothing else
    }
    EXPECT_TRUE(caught) << "no attempt was interrupted during its write";
  }
};

TEST_F(SignalCli, SigtermDuringAWriteKeepsTheOldOutput) {
  ExpectOldOutputKeptOn(SIGTERM);
}

TEST_F(SignalCli, SigintDuringAWriteKeepsTheOldOutput) {
  ExpectOldOutputKeptOn(SIGINT);
}

}  // namespace
}  // namespace macrocal
