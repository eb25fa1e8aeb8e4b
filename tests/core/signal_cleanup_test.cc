#include "macrocal/signal_cleanup.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <thread>
#include <vector>

#include "macrocal/atomic_file.h"

namespace macrocal {
namespace {

using ::testing::ElementsAre;
using ::testing::StartsWith;

class SignalCleanupTest : public ::testing::Test {
 protected:
  void SetUp() override {
    static int counter = 0;
    dir_ = std::filesystem::temp_directory_path() /
           ("macrocal_signal_cleanup_test." + std::to_string(::getpid()) + "." +
            std::to_string(counter++));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string Path(const std::string& name) const {
    return (dir_ / name).string();
  }
  static std::string Contents(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  }
  std::vector<std::string> Listing() const {
    std::vector<std::string> names;
    for (const auto& entry : std::filesystem::directory_iterator(dir_)) {
      names.push_back(entry.path().filename().string());
    }
    std::sort(names.begin(), names.end());
    return names;
  }
  // Waits up to 30 s for `pid`; SIGKILLs it after that. Its wait status.
  static int Wait(pid_t pid) {
    int status = 0;
    const auto deadline =
        std::chrono::steady_clock::now() + std::chrono::seconds(30);
    while (::waitpid(pid, &status, WNOHANG) == 0) {
      if (std::chrono::steady_clock::now() > deadline) {
        ::kill(pid, SIGKILL);
        ::waitpid(pid, &status, 0);
        ADD_FAILURE() << "the child did not end";
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    return status;
  }
  // The child starts from the default dispositions, whatever the test
  // runner inherited.
  static void DefaultDispositions() {
    for (int s : {SIGINT, SIGTERM, SIGHUP}) ::signal(s, SIG_DFL);
  }

  std::filesystem::path dir_;
};

TEST_F(SignalCleanupTest, RegistryClaimsAndReleasesSlots) {
  const int before = RegisteredTempFiles();
  const int slot = RegisterTempFile(Path("a"));
  ASSERT_GE(slot, 0);
  EXPECT_EQ(RegisteredTempFiles(), before + 1);
  UnregisterTempFile(slot);
  EXPECT_EQ(RegisteredTempFiles(), before);
  UnregisterTempFile(-1);  // harmless
  EXPECT_EQ(RegisterTempFile(""), -1);
  EXPECT_EQ(RegisterTempFile(std::string(kMaxTempPathBytes, 'x')), -1);
  const int again = RegisterTempFile(std::string(kMaxTempPathBytes - 1, 'x'));
  EXPECT_EQ(again, slot);  // the lowest free slot
  UnregisterTempFile(again);
  std::vector<int> slots;
  for (int i = 0; i < kMaxTempFiles + 2; ++i) {
    slots.push_back(RegisterTempFile(Path("f" + std::to_string(i))));
  }
  EXPECT_EQ(std::count(slots.begin(), slots.end(), -1), 2 + before);
  for (int s : slots) UnregisterTempFile(s);
  EXPECT_EQ(RegisteredTempFiles(), before);
}

TEST_F(SignalCleanupTest, HandlerRemovesTheRegisteredFilesAndDies) {
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    DefaultDispositions();
    InstallSignalCleanup();
    InstallSignalCleanup();  // twice is harmless
    std::ofstream(Path("registered")) << "x";
    std::ofstream(Path("other")) << "y";
    RegisterTempFile(Path("registered"));
    ::raise(SIGTERM);
    ::_exit(0);  // not reached
  }
  const int status = Wait(pid);
  ASSERT_TRUE(WIFSIGNALED(status)) << "exit status " << status;
  EXPECT_EQ(WTERMSIG(status), SIGTERM);
  EXPECT_THAT(Listing(), ElementsAre("other"));
}

TEST_F(SignalCleanupTest, IgnoredSignalsStayIgnored) {
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    DefaultDispositions();
    ::signal(SIGHUP, SIG_IGN);  // as under nohup
    InstallSignalCleanup();
    struct sigaction hup {
    }, term{};
    ::sigaction(SIGHUP, nullptr, &hup);
    ::sigaction(SIGTERM, nullptr, &term);
    ::_exit(hup.sa_handler == SIG_IGN && term.sa_handler != SIG_DFL &&
                    term.sa_handler != SIG_IGN
                ? 0
                : 1);
  }
  const int status = Wait(pid);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
}

class SignalDuringWriteTest : public SignalCleanupTest,
                              public ::testing::WithParamInterface<int> {};

// A write in progress, interrupted: the temporary goes, the old output
// stays, the process dies of the signal.
TEST_P(SignalDuringWriteTest, RemovesTheTemporaryAndKeepsTheOldFile) {
  const int signal_number = GetParam();
  const std::string path = Path("out.csv");
  std::ofstream(path) << "old\n";
  int ready[2];
  ASSERT_EQ(::pipe(ready), 0);
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    DefaultDispositions();
    InstallSignalCleanup();
    AtomicFileWriter writer(path);
    writer.stream() << std::string(1 << 20, 'n') << "\n";
    writer.stream().flush();
    const char byte = writer.status().ok() ? 'r' : 'e';
    if (::write(ready[1], &byte, 1) != 1) ::_exit(3);
    for (;;) ::pause();
  }
  ::close(ready[1]);
  char byte = 0;
  ASSERT_EQ(::read(ready[0], &byte, 1), 1);
  ::close(ready[0]);
  ASSERT_EQ(byte, 'r');
  // The temporary, half-written, sits beside the old file.
  const std::vector<std::string> during = Listing();
  ASSERT_EQ(during.size(), 2u);
  EXPECT_THAT(during[0],
              StartsWith(".out.csv.tmp." + std::to_string(pid) + "."));
  EXPECT_EQ(::kill(pid, signal_number), 0);
  const int status = Wait(pid);
  ASSERT_TRUE(WIFSIGNALED(status)) << "exit status " << status;
  EXPECT_EQ(WTERMSIG(status), signal_number);
  EXPECT_THAT(Listing(), ElementsAre("out.csv"));
  EXPECT_EQ(Contents(path), "old\n");
}

std::string SignalName(const ::testing::TestParamInfo<int>& param) {
  return sigabbrev_np(param.param);
}

INSTANTIATE_TEST_SUITE_P(Signals, SignalDuringWriteTest,
                         ::testing::Values(SIGTERM, SIGINT, SIGHUP),
                         SignalName);

}  // namespace
}  // namespace macrocal
