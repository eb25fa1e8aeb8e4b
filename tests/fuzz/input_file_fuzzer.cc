// ReadInputFile: the bytes of a regular file and of a pipe are read whole
// and unchanged, or refused for exactly the documented reasons (a NUL byte,
// more than max_bytes, and in a pipe a line over max_line_bytes) with a
// message that names the file.
//
// Input: byte 0 sets max_line_bytes (0: none), byte 1 max_bytes (0: the
// default); the rest is the file.
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>

#include "fuzz/fuzz_support.h"
#include "macrocal/input_file.h"

namespace macrocal::fuzz {
namespace {

// A private folder for this process's file, made once.
const std::string& Folder() {
  static const std::string folder = [] {
    std::string pattern = "/tmp/macrocal-fuzz-XXXXXX";
    if (::mkdtemp(pattern.data()) == nullptr) std::abort();
    return pattern;
  }();
  return folder;
}

// Why the content must be refused, or "" when it must be read ("NUL" when
// that is the only reason).
std::string Expected(std::string_view content, const InputLimits& limits,
                     bool stream) {
  std::string why;
  if (limits.max_bytes > 0 && content.size() > limits.max_bytes) {
    why = "larger";
  }
  if (content.find('\0') != std::string_view::npos) {
    why = why.empty() ? "NUL" : why + ", NUL";
  }
  if (!why.empty()) return why;
  if (stream && limits.max_line_bytes > 0) {
    size_t begin = 0;
    for (;;) {
      const size_t end = std::min(content.find('\n', begin), content.size());
      if (end - begin > limits.max_line_bytes) return "line";
      if (end == content.size()) break;
      begin = end + 1;
    }
  }
  return "";
}

void Check(const Result<std::string>& read, std::string_view content,
           const std::string& path, const std::string& expected,
           const char* kind) {
  const std::string what =
      std::string(kind) + " of " + std::to_string(content.size()) + " bytes";
  if (expected.empty()) {
    FUZZ_CHECK(read.ok(), what + " refused: " + read.status().message());
    FUZZ_CHECK(*read == content, what + " read with other bytes");
    return;
  }
  FUZZ_CHECK(!read.ok(), what + " read although " + expected);
  FUZZ_CHECK(
      read.status().message().compare(0, path.size() + 1, path + ":") == 0,
      "the message does not name the file: " + read.status().message());
  if (expected == "NUL") {
    FUZZ_CHECK(read.status().message().find("NUL") != std::string::npos,
               what + ": " + read.status().message());
  }
}

}  // namespace

void FuzzInputFile(std::string_view data) {
  if (data.size() < 2) return;
  InputLimits limits;
  limits.max_line_bytes = static_cast<unsigned char>(data[0]);
  limits.max_bytes = static_cast<unsigned char>(data[1]) * 16;
  const std::string_view content = data.substr(2);
  if (content.size() > 32768) return;  // within a pipe's buffer

  // A regular file.
  const std::string path = Folder() + "/input.txt";
  {
    std::FILE* f = std::fopen(path.c_str(), "wb");
    if (f == nullptr) std::abort();
    std::fwrite(content.data(), 1, content.size(), f);
    std::fclose(f);
  }
  Check(ReadInputFile(path, limits), content, path,
        Expected(content, limits, false), "a file");

  // A pipe, written whole before it is read.
  int fds[2];
  if (::pipe(fds) != 0) std::abort();
  if (!content.empty() && ::write(fds[1], content.data(), content.size()) !=
                              static_cast<ssize_t>(content.size())) {
    std::abort();
  }
  ::close(fds[1]);
  const std::string pipe_path = "/dev/fd/" + std::to_string(fds[0]);
  Check(ReadInputFile(pipe_path, limits), content, pipe_path,
        Expected(content, limits, true), "a pipe");
  ::close(fds[0]);
}

}  // namespace macrocal::fuzz

MACROCAL_FUZZ_TARGET(FuzzInputFile)
