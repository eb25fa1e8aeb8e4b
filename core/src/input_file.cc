#include "macrocal/input_file.h"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <memory>
#include <new>
#include <stdexcept>

#include "huge_pages.h"
#include "macrocal/memory_input.h"

namespace macrocal {
namespace {

constexpr size_t kStreamChunk = size_t{1} << 16;

std::string ErrnoText(int error) { return std::strerror(error); }

std::string Bytes(size_t n) {
  if (n >= (size_t{1} << 30)) {
    return std::to_string(n >> 30) + " GiB";
  }
  if (n >= (size_t{1} << 20)) return std::to_string(n >> 20) + " MiB";
  return std::to_string(n) + " bytes";
}

// 1-based line and column of byte `offset` of `text`.
std::string Position(const std::string& text, size_t offset) {
  const size_t line = 1 + static_cast<size_t>(std::count(
                              text.data(), text.data() + offset, '\n'));
  const size_t line_begin = text.rfind('\n', offset == 0 ? 0 : offset - 1);
  const size_t column =
      offset -
      (line_begin == std::string::npos || offset == 0 ? 0 : line_begin + 1) + 1;
  return std::to_string(line) + ":" + std::to_string(column);
}

// An anonymous in-memory file holding `text`, positioned at its start.
Status OpenMemoryInput(const std::string& name, const std::string& text,
                       int* fd) {
  *fd = ::memfd_create("macrocal-input", MFD_CLOEXEC);
  if (*fd < 0) {
    return Status(StatusCode::kIoError,
                  name + ": cannot hold in memory (" + ErrnoText(errno) + ")");
  }
  size_t done = 0;
  while (done < text.size()) {
    const ssize_t put = ::write(*fd, text.data() + done, text.size() - done);
    if (put < 0 && errno == EINTR) continue;
    if (put <= 0) {
      const int error = errno;
      ::close(*fd);
      *fd = -1;
      return Status(StatusCode::kIoError, name + ": cannot hold in memory (" +
                                              ErrnoText(error) + ")");
    }
    done += static_cast<size_t>(put);
  }
  if (::lseek(*fd, 0, SEEK_SET) != 0) {
    const int error = errno;
    ::close(*fd);
    *fd = -1;
    return Status(StatusCode::kIoError,
                  name + ": cannot hold in memory (" + ErrnoText(error) + ")");
  }
  return Status::Ok();
}

}  // namespace

std::string InputName(const std::string& path) {
  if (IsMemoryInputPath(path)) return MemoryInputName(path);
  return path == "-" ? std::string("standard input") : path;
}

size_t DefaultInputByteLimit() {
  size_t limit = SIZE_MAX;
  const long pages = ::sysconf(_SC_PHYS_PAGES);
  const long page_size = ::sysconf(_SC_PAGESIZE);
  if (pages > 0 && page_size > 0) {
    limit = static_cast<size_t>(pages) * static_cast<size_t>(page_size);
  }
  for (int resource : {RLIMIT_AS, RLIMIT_DATA}) {
    struct rlimit r {};
    if (::getrlimit(resource, &r) == 0 && r.rlim_cur != RLIM_INFINITY) {
      limit = std::min(limit, static_cast<size_t>(r.rlim_cur));
    }
  }
  return limit / 2;
}

InputDescriptor::~InputDescriptor() {
  if (fd_ > 0) ::close(fd_);
}

Status OpenInput(const std::string& path, InputDescriptor* input) {
  const std::string name = InputName(path);
  int fd = 0;
  if (IsMemoryInputPath(path)) {
    // Served from an anonymous in-memory file: read like a regular file.
    std::shared_ptr<const std::string> text = MemoryInputText(path);
    if (text == nullptr) {
      return Status(StatusCode::kNotFound, name + ": no such file");
    }
    if (Status s = OpenMemoryInput(name, *text, &fd); !s.ok()) return s;
  } else if (path != "-") {
    do {
      fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    } while (fd < 0 && errno == EINTR);
    if (fd < 0) {
      const int error = errno;
      if (error == ENOENT) {
        return Status(StatusCode::kNotFound, name + ": no such file");
      }
      return Status(StatusCode::kNotFound,
                    name + ": cannot open (" + ErrnoText(error) + ")");
    }
  }
  input->fd_ = fd;
  struct stat info {};
  if (::fstat(fd, &info) != 0) {
    return Status(StatusCode::kIoError,
                  name + ": cannot read (" + ErrnoText(errno) + ")");
  }
  if (S_ISDIR(info.st_mode)) {
    return InvalidInput(name + ": is a directory, not a file");
  }
  input->regular_ = S_ISREG(info.st_mode);
  input->size_ = input->regular_ ? static_cast<uint64_t>(info.st_size) : 0;
  return Status::Ok();
}

Result<std::string> ReadInputFile(const std::string& path,
                                  const InputLimits& limits) {
  const std::string name = InputName(path);
  const size_t max_bytes =
      limits.max_bytes > 0 ? limits.max_bytes : DefaultInputByteLimit();
  InputDescriptor input;
  if (Status s = OpenInput(path, &input); !s.ok()) return s;
  const int fd = input.fd();
  const bool regular = input.regular();
  struct stat info {};
  info.st_size = static_cast<off_t>(input.size());
  if (regular && static_cast<uint64_t>(info.st_size) > max_bytes) {
    return InvalidInput(
        name + ": the file (" + Bytes(static_cast<size_t>(info.st_size)) +
        ") is larger than the input limit of " + Bytes(max_bytes) +
        " (half of the memory this process may use)");
  }
  std::string text;
  size_t used = 0;
  size_t line_begin = 0;  // streams: offset of the current line
  try {
    // A regular file: one read() fills the buffer and a second sees the
    // end. Streams grow the buffer as they go.
    // At most max_bytes + 1 bytes are held: one more than the limit tells
    // an input over it (a stream shorter than a chunk included).
    const size_t held_limit = max_bytes == SIZE_MAX ? max_bytes : max_bytes + 1;
    const size_t capacity = regular && info.st_size > 0
                                ? static_cast<size_t>(info.st_size) + 1
                                : std::min(kStreamChunk, held_limit);
    text.reserve(capacity);
    AdviseHugePages(text.data(), text.capacity());
    text.resize(capacity);
    for (;;) {
      if (used == text.size()) {
        text.resize(std::min(held_limit, text.size() * 2));
      }
      const ssize_t got = ::read(fd, text.data() + used, text.size() - used);
      if (got < 0) {
        if (errno == EINTR) continue;
        return Status(StatusCode::kIoError,
                      name + ": cannot read (" + ErrnoText(errno) + ")");
      }
      if (got == 0) break;
      const char* const chunk = text.data() + used;
      const size_t n = static_cast<size_t>(got);
      if (const void* nul = std::memchr(chunk, '\0', n)) {
        const size_t at =
            static_cast<size_t>(static_cast<const char*>(nul) - text.data());
        return InvalidInput(name + ":" + Position(text, at) +
                            ": a NUL byte: this is binary data, not a text "
                            "file");
      }
      if (!regular && limits.max_line_bytes > 0) {
        const char* const chunk_end = chunk + n;
        for (const char* p = chunk;;) {
          const char* const newline = static_cast<const char*>(
              std::memchr(p, '\n', static_cast<size_t>(chunk_end - p)));
          const size_t line_end = static_cast<size_t>(
              (newline ? newline : chunk_end) - text.data());
          if (line_end - line_begin > limits.max_line_bytes) {
            return InvalidInput(name + ":" + Position(text, line_begin) +
                                ": the line is longer than " +
                                Bytes(limits.max_line_bytes));
          }
          if (newline == nullptr) break;
          line_begin = line_end + 1;
          p = newline + 1;
        }
      }
      used += n;
      if (used > max_bytes) {
        return InvalidInput(name + ": the input is larger than the limit of " +
                            Bytes(max_bytes) +
                            " (half of the memory this process may use)");
      }
    }
    text.resize(used);
  } catch (const std::bad_alloc&) {
    return Status(StatusCode::kIoError,
                  name + ": out of memory after reading " + Bytes(used));
  } catch (const std::length_error&) {
    return Status(StatusCode::kIoError,
                  name + ": out of memory after reading " + Bytes(used));
  }
  return text;
}

}  // namespace macrocal
