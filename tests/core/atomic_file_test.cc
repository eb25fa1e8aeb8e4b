#include "macrocal/atomic_file.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include "macrocal/signal_cleanup.h"

namespace macrocal {
namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;

class AtomicFileWriterTest : public ::testing::Test {
 protected:
  void SetUp() override {
    static int counter = 0;
    dir_ = std::filesystem::temp_directory_path() /
           ("macrocal_atomic_file_test." + std::to_string(::getpid()) + "." +
            std::to_string(counter++));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ignored;
    std::filesystem::permissions(dir_, std::filesystem::perms::owner_all,
                                 std::filesystem::perm_options::add, ignored);
    std::filesystem::remove_all(dir_, ignored);
  }

  std::string Path(const std::string& name) const {
    return (dir_ / name).string();
  }
  static std::string Contents(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  }
  // Every file in the test directory, by name.
  std::vector<std::string> Listing() const {
    std::vector<std::string> names;
    for (const auto& entry : std::filesystem::directory_iterator(dir_)) {
      names.push_back(entry.path().filename().string());
    }
    std::sort(names.begin(), names.end());
    return names;
  }

  std::filesystem::path dir_;
};

TEST_F(AtomicFileWriterTest, CommitWritesTheFile) {
  const std::string path = Path("out.csv");
  {
    AtomicFileWriter writer(path);
    ASSERT_TRUE(writer.status().ok()) << writer.status().message();
    writer.stream() << "a,b\n1,2\n";
    const Status status = writer.Commit();
    ASSERT_TRUE(status.ok()) << status.message();
    EXPECT_TRUE(writer.status().ok());
    EXPECT_EQ(Contents(path), "a,b\n1,2\n");
  }
  EXPECT_EQ(Contents(path), "a,b\n1,2\n");
  EXPECT_THAT(Listing(), ::testing::ElementsAre("out.csv"));
}

TEST_F(AtomicFileWriterTest, NothingVisibleBeforeCommit) {
  const std::string path = Path("out.csv");
  AtomicFileWriter writer(path);
  ASSERT_TRUE(writer.status().ok());
  writer.stream() << "partial";
  writer.stream().flush();
  EXPECT_FALSE(std::filesystem::exists(path));
  // The content sits in a hidden temporary beside the destination.
  const std::vector<std::string> names = Listing();
  ASSERT_EQ(names.size(), 1u);
  EXPECT_THAT(names[0],
              StartsWith(".out.csv.tmp." + std::to_string(::getpid()) + "."));
  EXPECT_EQ(Contents(Path(names[0])), "partial");
  ASSERT_TRUE(writer.Commit().ok());
  EXPECT_EQ(Contents(path), "partial");
  EXPECT_THAT(Listing(), ::testing::ElementsAre("out.csv"));
}

TEST_F(AtomicFileWriterTest, ReplacesAnExistingFileOnlyOnCommit) {
  const std::string path = Path("out.csv");
  ASSERT_TRUE(WriteFileAtomically(path, "old\n").ok());
  AtomicFileWriter writer(path);
  ASSERT_TRUE(writer.status().ok());
  writer.stream() << "new\n";
  writer.stream().flush();
  EXPECT_EQ(Contents(path), "old\n");
  ASSERT_TRUE(writer.Commit().ok());
  EXPECT_EQ(Contents(path), "new\n");
}

TEST_F(AtomicFileWriterTest, DestructorWithoutCommitRollsBack) {
  const std::string path = Path("out.csv");
  {
    AtomicFileWriter writer(path);
    ASSERT_TRUE(writer.status().ok());
    writer.stream() << "half-written";
  }
  EXPECT_FALSE(std::filesystem::exists(path));
  EXPECT_TRUE(Listing().empty());

  // An existing destination is left untouched.
  ASSERT_TRUE(WriteFileAtomically(path, "keep\n").ok());
  {
    AtomicFileWriter writer(path);
    writer.stream() << "discarded";
  }
  EXPECT_EQ(Contents(path), "keep\n");
  EXPECT_THAT(Listing(), ::testing::ElementsAre("out.csv"));
}

TEST_F(AtomicFileWriterTest, ConcurrentWritersUseDistinctTemporaries) {
  const std::string path = Path("out.csv");
  AtomicFileWriter first(path);
  AtomicFileWriter second(path);
  ASSERT_TRUE(first.status().ok());
  ASSERT_TRUE(second.status().ok());
  first.stream() << "first";
  second.stream() << "second";
  EXPECT_EQ(Listing().size(), 2u);
  ASSERT_TRUE(first.Commit().ok());
  ASSERT_TRUE(second.Commit().ok());
  EXPECT_EQ(Contents(path), "second");
  EXPECT_THAT(Listing(), ::testing::ElementsAre("out.csv"));
}

TEST_F(AtomicFileWriterTest, MissingDirectory) {
  const std::string missing = Path("no_such_dir");
  const std::string path = missing + "/out.csv";
  AtomicFileWriter writer(path);
  EXPECT_EQ(writer.status().code(), StatusCode::kIoError);
  EXPECT_THAT(writer.status().message(), HasSubstr(path));
  EXPECT_THAT(writer.status().message(), HasSubstr("'" + missing + "'"));
  EXPECT_THAT(writer.status().message(), HasSubstr("does not exist"));
  writer.stream() << "ignored";  // harmless
  const Status status = writer.Commit();
  EXPECT_EQ(status.code(), StatusCode::kIoError);
  EXPECT_FALSE(std::filesystem::exists(missing));
  EXPECT_TRUE(Listing().empty());
}

TEST_F(AtomicFileWriterTest, ParentIsAFile) {
  ASSERT_TRUE(WriteFileAtomically(Path("file"), "x").ok());
  AtomicFileWriter writer(Path("file") + "/out.csv");
  EXPECT_EQ(writer.status().code(), StatusCode::kIoError);
  EXPECT_THAT(writer.status().message(), HasSubstr("not a"));
}

TEST_F(AtomicFileWriterTest, DestinationIsADirectory) {
  std::filesystem::create_directory(dir_ / "sub");
  AtomicFileWriter writer(Path("sub"));
  EXPECT_EQ(writer.status().code(), StatusCode::kIoError);
  EXPECT_THAT(writer.status().message(), StartsWith(Path("sub") + ": "));
  EXPECT_EQ(writer.Commit().code(), StatusCode::kIoError);
  EXPECT_TRUE(std::filesystem::is_directory(dir_ / "sub"));
}

TEST_F(AtomicFileWriterTest, UnwritableDirectory) {
  if (::geteuid() == 0) GTEST_SKIP() << "root can write anywhere";
  const std::filesystem::path locked = dir_ / "locked";
  std::filesystem::create_directory(locked);
  std::filesystem::permissions(locked, std::filesystem::perms::owner_read |
                                           std::filesystem::perms::owner_exec);
  const std::string path = (locked / "out.csv").string();
  AtomicFileWriter writer(path);
  EXPECT_EQ(writer.status().code(), StatusCode::kIoError);
  EXPECT_THAT(writer.status().message(), StartsWith(path + ": "));
  EXPECT_THAT(writer.status().message(), HasSubstr("ermission denied"));
  std::filesystem::permissions(locked, std::filesystem::perms::owner_all);
}

TEST_F(AtomicFileWriterTest, StreamFailureFailsCommitAndRollsBack) {
  const std::string path = Path("out.csv");
  ASSERT_TRUE(WriteFileAtomically(path, "old\n").ok());
  AtomicFileWriter writer(path);
  ASSERT_TRUE(writer.status().ok());
  writer.stream() << "new\n";
  writer.stream().setstate(std::ios::badbit);  // as after a failed write
  const Status status = writer.Commit();
  EXPECT_EQ(status.code(), StatusCode::kIoError);
  EXPECT_THAT(status.message(), StartsWith(path + ": "));
  EXPECT_EQ(writer.status().code(), StatusCode::kIoError);
  EXPECT_EQ(Contents(path), "old\n");
  EXPECT_THAT(Listing(), ::testing::ElementsAre("out.csv"));
}

TEST_F(AtomicFileWriterTest, CommitTwiceIsHarmless) {
  const std::string path = Path("out.csv");
  AtomicFileWriter writer(path);
  writer.stream() << "x";
  ASSERT_TRUE(writer.Commit().ok());
  EXPECT_TRUE(writer.Commit().ok());
  EXPECT_EQ(Contents(path), "x");
}

TEST_F(AtomicFileWriterTest, RelativePathInTheCurrentDirectory) {
  const std::filesystem::path previous = std::filesystem::current_path();
  std::filesystem::current_path(dir_);
  const Status status = WriteFileAtomically("rel.csv", "r\n");
  std::filesystem::current_path(previous);
  ASSERT_TRUE(status.ok()) << status.message();
  EXPECT_EQ(Contents(Path("rel.csv")), "r\n");
  EXPECT_THAT(Listing(), ::testing::ElementsAre("rel.csv"));
}

TEST_F(AtomicFileWriterTest, DashWritesToStandardOutput) {
  ::testing::internal::CaptureStdout();
  {
    AtomicFileWriter writer("-");
    EXPECT_TRUE(writer.status().ok());
    writer.stream() << "to stdout\n";
    EXPECT_TRUE(writer.Commit().ok());
  }
  EXPECT_TRUE(WriteFileAtomically("-", "again\n").ok());
  EXPECT_EQ(::testing::internal::GetCapturedStdout(), "to stdout\nagain\n");
  EXPECT_FALSE(std::filesystem::exists("-"));
}

TEST_F(AtomicFileWriterTest, WriteFileAtomically) {
  const std::string path = Path("whole.bin");
  const std::string content("binary\0with\r\nbytes", 18);
  ASSERT_TRUE(WriteFileAtomically(path, content).ok());
  EXPECT_EQ(Contents(path), content);
  ASSERT_TRUE(WriteFileAtomically(path, "").ok());
  EXPECT_EQ(Contents(path), "");
  EXPECT_THAT(Listing(), ::testing::ElementsAre("whole.bin"));

  const Status status = WriteFileAtomically(Path("nope") + "/x.csv", "x");
  EXPECT_EQ(status.code(), StatusCode::kIoError);
  EXPECT_THAT(status.message(), HasSubstr(Path("nope")));
}

TEST_F(AtomicFileWriterTest, WritesTheFileASymbolicLinkPointsTo) {
  ASSERT_TRUE(WriteFileAtomically(Path("target.csv"), "old\n").ok());
  std::filesystem::create_symlink("target.csv", dir_ / "link.csv");
  const Status status = WriteFileAtomically(Path("link.csv"), "new\n");
  ASSERT_TRUE(status.ok()) << status.message();
  EXPECT_TRUE(std::filesystem::is_symlink(dir_ / "link.csv"));
  EXPECT_EQ(Contents(Path("target.csv")), "new\n");
  EXPECT_THAT(Listing(), ::testing::ElementsAre("link.csv", "target.csv"));
}

TEST_F(AtomicFileWriterTest, TheTemporaryGoesBesideTheLinkTarget) {
  std::filesystem::create_directory(dir_ / "sub");
  ASSERT_TRUE(WriteFileAtomically(Path("target.csv"), "old\n").ok());
  std::filesystem::create_symlink("../target.csv", dir_ / "sub" / "link.csv");
  std::filesystem::create_symlink(dir_ / "sub" / "link.csv",
                                  dir_ / "sub" / "chain.csv");
  AtomicFileWriter writer(Path("sub/chain.csv"));
  ASSERT_TRUE(writer.status().ok()) << writer.status().message();
  writer.stream() << "new\n";
  writer.stream().flush();
  const std::vector<std::string> names = Listing();
  ASSERT_EQ(names.size(), 3u);
  EXPECT_THAT(names[0], StartsWith(".target.csv.tmp."));
  ASSERT_TRUE(writer.Commit().ok());
  EXPECT_EQ(Contents(Path("target.csv")), "new\n");
  EXPECT_TRUE(std::filesystem::is_symlink(dir_ / "sub" / "link.csv"));
  EXPECT_TRUE(std::filesystem::is_symlink(dir_ / "sub" / "chain.csv"));
  EXPECT_THAT(Listing(), ::testing::ElementsAre("sub", "target.csv"));
}

TEST_F(AtomicFileWriterTest, ADanglingLinkCreatesItsTarget) {
  std::filesystem::create_symlink("made.csv", dir_ / "dangling.csv");
  ASSERT_TRUE(WriteFileAtomically(Path("dangling.csv"), "x\n").ok());
  EXPECT_TRUE(std::filesystem::is_symlink(dir_ / "dangling.csv"));
  EXPECT_EQ(Contents(Path("made.csv")), "x\n");

  std::filesystem::create_symlink("no_dir/f.csv", dir_ / "nowhere.csv");
  const Status status = WriteFileAtomically(Path("nowhere.csv"), "x");
  EXPECT_EQ(status.code(), StatusCode::kIoError);
  EXPECT_THAT(status.message(),
              StartsWith(Path("nowhere.csv") + " (a symbolic link to '" +
                         Path("no_dir/f.csv") +
                         "'): cannot write: the "
                         "directory"));
}

TEST_F(AtomicFileWriterTest, ALinkLoopIsAnError) {
  std::filesystem::create_symlink("b", dir_ / "a");
  std::filesystem::create_symlink("a", dir_ / "b");
  const Status status = WriteFileAtomically(Path("a"), "x");
  EXPECT_EQ(status.code(), StatusCode::kIoError);
  EXPECT_EQ(status.message(),
            Path("a") + ": too many levels of symbolic links; cannot write it");
  EXPECT_THAT(Listing(), ::testing::ElementsAre("a", "b"));
}

// A PID that ran and has ended.
pid_t DeadPid() {
  const pid_t pid = ::fork();
  if (pid == 0) ::_exit(0);
  ::waitpid(pid, nullptr, 0);
  return pid;
}

TEST_F(AtomicFileWriterTest, RemovesStaleTemporariesOfEndedProcesses) {
  const std::string dead = std::to_string(DeadPid());
  const std::string self = std::to_string(::getpid());
  const std::vector<std::string> stale = {".out.csv.tmp." + dead + ".0",
                                          ".out.csv.tmp.999999999.17"};
  const std::vector<std::string> kept = {
      ".out.csv.tmp.1.0",                 // PID 1 runs
      ".out.csv.tmp." + self + ".1000",   // this process: maybe in use
      ".other.csv.tmp." + dead + ".0",    // another destination
      ".out.csv.tmp." + dead + ".0.bak",  // not a temporary's name
      ".out.csv.tmp.x" + dead + ".0",     // not a PID
      ".out.csv.tmp.0.0",                 // PID 0 is no process
      ".out.csv.tmp.99999999999999.0",    // beyond any pid_t
      "out.csv.tmp." + dead + ".0"};      // not hidden
  for (const auto& name : stale) std::ofstream(Path(name)) << "stale";
  for (const auto& name : kept) std::ofstream(Path(name)) << "kept";
  // A directory of that name is not a file this program wrote.
  const std::string dir_name = ".out.csv.tmp." + dead + ".1";
  std::filesystem::create_directory(dir_ / dir_name);

  ASSERT_TRUE(WriteFileAtomically(Path("out.csv"), "new\n").ok());
  std::vector<std::string> expected = kept;
  expected.push_back(dir_name);
  expected.push_back("out.csv");
  std::sort(expected.begin(), expected.end());
  EXPECT_EQ(Listing(), expected);
  EXPECT_EQ(Contents(Path("out.csv")), "new\n");
}

TEST_F(AtomicFileWriterTest, StaleTemporariesBesideALinkTarget) {
  const std::string dead = std::to_string(DeadPid());
  std::filesystem::create_directory(dir_ / "sub");
  std::filesystem::create_symlink("../target.csv", dir_ / "sub" / "link.csv");
  std::ofstream(Path(".target.csv.tmp." + dead + ".0")) << "stale";
  ASSERT_TRUE(WriteFileAtomically(Path("sub/link.csv"), "x").ok());
  EXPECT_THAT(Listing(), ::testing::ElementsAre("sub", "target.csv"));
}

TEST_F(AtomicFileWriterTest, TheTemporaryIsRegisteredWhileItExists) {
  const int before = RegisteredTempFiles();
  {
    AtomicFileWriter writer(Path("out.csv"));
    EXPECT_EQ(RegisteredTempFiles(), before + 1);
    ASSERT_TRUE(writer.Commit().ok());
    EXPECT_EQ(RegisteredTempFiles(), before);
  }
  {
    AtomicFileWriter writer(Path("out.csv"));
    EXPECT_EQ(RegisteredTempFiles(), before + 1);
  }
  EXPECT_EQ(RegisteredTempFiles(), before);
  {
    AtomicFileWriter writer("-");
    AtomicFileWriter device("/dev/null");
    AtomicFileWriter failed(Path("no_dir/out.csv"));
    EXPECT_EQ(RegisteredTempFiles(), before);
  }
}

}  // namespace
}  // namespace macrocal
