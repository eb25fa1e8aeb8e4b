#include "macrocal/output_paths.h"

#include <fcntl.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>

namespace macrocal {
namespace {

using ::testing::HasSubstr;

class OutputPathsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    static int counter = 0;
    dir_ = std::filesystem::temp_directory_path() /
           ("macrocal_output_paths_test." + std::to_string(::getpid()) + "." +
            std::to_string(counter++));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string Path(const std::string& name) const {
    return (dir_ / name).string();
  }
  std::string Touch(const std::string& name) const {
    std::ofstream(Path(name)) << name << "\n";
    return Path(name);
  }

  std::filesystem::path dir_;
};

TEST_F(OutputPathsTest, DistinctFilesPass) {
  const std::string in = Touch("obs.csv");
  Touch("old.json");
  EXPECT_TRUE(CheckOutputPaths(
                  {{"input", in}, {"--params", Touch("p.json")}},
                  {{"-o", Path("old.json")}, {"--residuals", Path("new.csv")}})
                  .ok());
}

TEST_F(OutputPathsTest, OutputIsAnInput) {
  const std::string in = Touch("obs.csv");
  const Status s = CheckOutputPaths({{"input", in}}, {{"-o", in}});
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(s.message(), "-o '" + in + "' and input '" + in +
                             "' are the same file: writing the output would "
                             "destroy the input; choose another output file");
}

TEST_F(OutputPathsTest, OutputIsASymbolicLinkToAnInput) {
  const std::string in = Touch("obs.csv");
  std::filesystem::create_symlink("obs.csv", Path("link.csv"));
  std::filesystem::create_symlink("link.csv", Path("link2.csv"));
  for (const char* link : {"link.csv", "link2.csv"}) {
    const Status s = CheckOutputPaths({{"input", in}, {"--hold-file", ""}},
                                      {{"--residuals", Path(link)}});
    EXPECT_EQ(s.code(), StatusCode::kInvalidArgument) << link;
    EXPECT_THAT(s.message(), HasSubstr("--residuals '" + Path(link) +
                                       "' and input '" + in + "'"));
    EXPECT_THAT(s.message(),
                HasSubstr("(both resolve to '" +
                          std::filesystem::canonical(in).string() + "')"));
  }
}

TEST_F(OutputPathsTest, OutputIsAHardLinkToAnInput) {
  const std::string in = Touch("obs.csv");
  std::filesystem::create_hard_link(in, Path("hard.csv"));
  const Status s =
      CheckOutputPaths({{"--anchors", in}}, {{"-o", Path("hard.csv")}});
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), HasSubstr("(hard links to one file)"));
  EXPECT_THAT(s.message(), HasSubstr("--anchors '" + in + "'"));
}

TEST_F(OutputPathsTest, TwoOutputsThatDoNotExistYet) {
  const std::filesystem::path previous = std::filesystem::current_path();
  std::filesystem::current_path(dir_);
  const Status s =
      CheckOutputPaths({}, {{"-o", "r.csv"}, {"--residuals", "./r.csv"}});
  const Status absolute =
      CheckOutputPaths({}, {{"-o", "r.csv"}, {"--residuals", Path("r.csv")}});
  std::filesystem::current_path(previous);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(),
              HasSubstr("-o 'r.csv' and --residuals './r.csv' are the same "
                        "file"));
  EXPECT_THAT(s.message(), HasSubstr("one output would replace the other"));
  EXPECT_EQ(absolute.code(), StatusCode::kInvalidArgument);
}

TEST_F(OutputPathsTest, TwoExistingOutputsThroughALink) {
  Touch("out.json");
  std::filesystem::create_symlink(Path("out.json"), Path("link.json"));
  const Status s = CheckOutputPaths(
      {}, {{"-o", Path("out.json")}, {"--truth-params", Path("link.json")}});
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), HasSubstr("--truth-params '" + Path("link.json")));
}

TEST_F(OutputPathsTest, ADanglingLinkNamesTheFileItWouldCreate) {
  std::filesystem::create_symlink("params.json", Path("dangling.json"));
  const Status s = CheckOutputPaths(
      {},
      {{"-o", Path("params.json")}, {"--residuals", Path("dangling.json")}});
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(),
              HasSubstr("both lead to '" +
                        std::filesystem::weakly_canonical(dir_).string() +
                        "/params.json'"));
}

TEST_F(OutputPathsTest, StandardOutputTwice) {
  const Status s = CheckOutputPaths({}, {{"-o", "-"}, {"--residuals", "-"}});
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(s.message(),
            "-o and --residuals both write to standard output; give one of "
            "them a file");
  OutputCheckOptions allow;
  allow.allow_shared_stdout = true;
  EXPECT_TRUE(
      CheckOutputPaths({}, {{"-o", "-"}, {"--residuals", "-"}}, allow).ok());
}

TEST_F(OutputPathsTest, DevicesAreWrittenInPlaceAndNeverClash) {
  const Status s =
      CheckOutputPaths({{"input", "/dev/null"}},
                       {{"-o", "/dev/null"}, {"--residuals", "/dev/null"}});
  EXPECT_TRUE(s.ok()) << s.message();
}

TEST_F(OutputPathsTest, EmptyAndMissingPathsAreLeftToTheReader) {
  EXPECT_TRUE(CheckOutputPaths({{"input", Path("missing.csv")}, {"--a", ""}},
                               {{"-o", Path("missing.csv")}, {"--b", ""}})
                  .ok());
}

// Runs `check` with descriptor `fd` (0 or 1) replaced by `path`.
template <typename Check>
Status WithDescriptor(int fd, const std::string& path, Check check) {
  const int saved = ::dup(fd);
  const int file = ::open(path.c_str(), fd == 0 ? O_RDONLY : O_WRONLY);
  ::dup2(file, fd);
  ::close(file);
  const Status s = check();
  ::dup2(saved, fd);
  ::close(saved);
  return s;
}

TEST_F(OutputPathsTest, StandardInputIsComparedThroughItsDescriptor) {
  const std::string in = Touch("obs.csv");
  const Status s = WithDescriptor(0, in, [&] {
    return CheckOutputPaths({{"input", "-"}}, {{"-o", in}});
  });
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), HasSubstr("-o '" + in +
                                     "' and input (standard input) are the "
                                     "same file"));
}

TEST_F(OutputPathsTest, StandardOutputIsComparedThroughItsDescriptor) {
  const std::string in = Touch("obs.csv");
  const std::string other = Touch("other.csv");
  std::cout.flush();
  const Status clash = WithDescriptor(1, in, [&] {
    return CheckOutputPaths({{"input", in}}, {{"-o", "-"}});
  });
  const Status fine = WithDescriptor(1, other, [&] {
    return CheckOutputPaths({{"input", in}}, {{"-o", "-"}});
  });
  EXPECT_EQ(clash.code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(clash.message(), HasSubstr("-o (standard output) and input '" +
                                         in + "' are the same file"));
  EXPECT_TRUE(fine.ok()) << fine.message();
}

TEST_F(OutputPathsTest, FollowSymlinks) {
  Touch("target.csv");
  std::filesystem::create_directory(dir_ / "sub");
  std::filesystem::create_symlink("../target.csv", dir_ / "sub" / "up.csv");
  std::filesystem::create_symlink(dir_ / "sub" / "up.csv", Path("abs.csv"));
  EXPECT_EQ(*FollowSymlinks(Path("target.csv")), Path("target.csv"));
  EXPECT_EQ(*FollowSymlinks(Path("none.csv")), Path("none.csv"));
  EXPECT_EQ(*FollowSymlinks(Path("abs.csv")), Path("sub/../target.csv"));
  std::filesystem::create_symlink("gone.csv", Path("dangling.csv"));
  EXPECT_EQ(*FollowSymlinks(Path("dangling.csv")), Path("gone.csv"));
  std::filesystem::create_symlink("loop2", Path("loop1"));
  std::filesystem::create_symlink("loop1", Path("loop2"));
  const Result<std::string> loop = FollowSymlinks(Path("loop1"));
  ASSERT_FALSE(loop.ok());
  EXPECT_EQ(loop.status().code(), StatusCode::kIoError);
  EXPECT_EQ(loop.status().message(),
            Path("loop1") + ": too many levels of symbolic links");
}

}  // namespace
}  // namespace macrocal
