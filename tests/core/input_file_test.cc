// ReadInputFile's byte limit holds for streams as for regular files.
#include "macrocal/input_file.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <string>

namespace macrocal {
namespace {

using ::testing::HasSubstr;

// Reads `content` through a pipe (written whole first: it fits the buffer).
Result<std::string> ReadPipe(const std::string& content, size_t max_bytes) {
  int fds[2];
  EXPECT_EQ(::pipe(fds), 0);
  EXPECT_EQ(::write(fds[1], content.data(), content.size()),
            static_cast<ssize_t>(content.size()));
  ::close(fds[1]);
  InputLimits limits;
  limits.max_bytes = max_bytes;
  Result<std::string> r =
      ReadInputFile("/dev/fd/" + std::to_string(fds[0]), limits);
  ::close(fds[0]);
  return r;
}

// Found by fuzz_input_file: a stream shorter than one read chunk (64 KiB)
// was accepted whatever max_bytes said.
TEST(ReadInputFile, StreamOverMaxBytesIsRefusedEvenWhenShort) {
  Result<std::string> over = ReadPipe(std::string(40, 'x'), 32);
  ASSERT_FALSE(over.ok());
  EXPECT_THAT(over.status().message(),
              HasSubstr("larger than the limit of 32 bytes"));
  Result<std::string> at = ReadPipe(std::string(32, 'x'), 32);
  ASSERT_TRUE(at.ok()) << at.status().message();
  EXPECT_EQ(*at, std::string(32, 'x'));
}

TEST(ReadInputFile, StreamLongerThanAChunkStopsAtMaxBytes) {
  Result<std::string> over = ReadPipe(std::string(60000, 'x'), 50000);
  ASSERT_FALSE(over.ok());
  EXPECT_THAT(over.status().message(), HasSubstr("larger than the limit"));
}

}  // namespace
}  // namespace macrocal
