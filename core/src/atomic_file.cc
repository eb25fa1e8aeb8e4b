#include "macrocal/atomic_file.h"

#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>

#include "macrocal/output_paths.h"
#include "macrocal/signal_cleanup.h"

namespace macrocal {
namespace {

Status IoError(std::string message) {
  return Status(StatusCode::kIoError, std::move(message));
}

// The reason for a failed stream operation: errno when the library set it.
std::string StreamFailureReason(int error) {
  return error != 0 ? std::string(std::strerror(error)) : "write failed";
}

std::atomic<unsigned long> temp_counter{0};

constexpr char kTempInfix[] = ".tmp.";

// ".NAME.tmp.PID.N": the temporary of a write to NAME.
std::string TemporaryName(const std::string& base, pid_t pid, unsigned long n) {
  return "." + base + kTempInfix + std::to_string(pid) + "." +
         std::to_string(n);
}

// A run of decimal digits, as a number that fits in `max`; nullopt if not.
std::optional<uint64_t> Decimal(std::string_view text, uint64_t max) {
  if (text.empty() || text.size() > 19) return std::nullopt;
  uint64_t value = 0;
  for (char c : text) {
    if (c < '0' || c > '9') return std::nullopt;
    value = value * 10 + static_cast<uint64_t>(c - '0');
  }
  if (value > max) return std::nullopt;
  return value;
}

// The PID in `name` when it is TemporaryName(base, PID, N) for some N.
std::optional<pid_t> TemporaryPid(std::string_view name,
                                  const std::string& base) {
  const std::string prefix = "." + base + kTempInfix;
  if (name.size() <= prefix.size() || name.substr(0, prefix.size()) != prefix)
    return std::nullopt;
  name.remove_prefix(prefix.size());
  const size_t dot = name.find('.');
  if (dot == std::string_view::npos) return std::nullopt;
  const std::optional<uint64_t> pid =
      Decimal(name.substr(0, dot),
              static_cast<uint64_t>(std::numeric_limits<pid_t>::max()));
  if (!pid || *pid == 0 || !Decimal(name.substr(dot + 1), UINT64_MAX)) {
    return std::nullopt;
  }
  return static_cast<pid_t>(*pid);
}

// Removes the temporaries other processes of this program left beside
// `base` when they died without cleaning up (SIGKILL, a power cut): regular
// files named TemporaryName(base, PID, N) whose PID no longer runs.
void RemoveStaleTemporaries(const std::filesystem::path& directory,
                            const std::string& base) {
  std::error_code error;
  std::filesystem::directory_iterator it(directory, error);
  if (error) return;
  const pid_t self = ::getpid();
  for (; it != std::filesystem::directory_iterator(); it.increment(error)) {
    if (error) return;
    const std::string name = it->path().filename().string();
    const std::optional<pid_t> pid = TemporaryPid(name, base);
    if (!pid || *pid == self) continue;
    if (::kill(*pid, 0) == 0 || errno != ESRCH) continue;  // alive, or not ours
    struct stat info {};
    if (::lstat(it->path().c_str(), &info) != 0 || !S_ISREG(info.st_mode)) {
      continue;
    }
    ::unlink(it->path().c_str());
  }
}

// Whether two paths are the same file (both exist).
bool SameInode(const std::string& a, const std::string& b) {
  struct stat info_a {};
  struct stat info_b {};
  return ::stat(a.c_str(), &info_a) == 0 && ::stat(b.c_str(), &info_b) == 0 &&
         info_a.st_dev == info_b.st_dev && info_a.st_ino == info_b.st_ino;
}

}  // namespace

AtomicFileWriter::AtomicFileWriter(std::string path) : path_(std::move(path)) {
  if (path_ == "-") {
    to_stdout_ = true;
    return;
  }
  std::error_code error;
  if (std::filesystem::is_directory(path_, error)) {
    status_ = IoError(path_ + ": cannot write: it is a directory");
    return;
  }
  // stat(2) follows every link, also /dev/stdout's: a device or FIFO is
  // written in place.
  const auto existing = std::filesystem::status(path_, error).type();
  if (existing != std::filesystem::file_type::not_found &&
      existing != std::filesystem::file_type::regular && !error) {
    OpenDirect();
    return;
  }
  Result<std::string> target = FollowSymlinks(path_);
  if (!target.ok()) {
    status_ = IoError(target.status().message() + "; cannot write it");
    return;
  }
  target_path_ = *target;
  if (existing == std::filesystem::file_type::regular &&
      !SameInode(path_, target_path_)) {
    // A link the file system resolves otherwise than its text says (such as
    // /proc/self/fd/N): write through it, as there is no name to rename onto.
    OpenDirect();
    return;
  }
  const std::string shown =
      target_path_ == path_
          ? path_
          : path_ + " (a symbolic link to '" + target_path_ + "')";
  const std::filesystem::path destination(target_path_);
  const std::string base = destination.filename().string();
  if (base.empty() || base == "." || base == "..") {
    status_ = IoError(shown + ": cannot write: not a file name");
    return;
  }
  std::filesystem::path directory = destination.parent_path();
  if (directory.empty()) directory = ".";
  const auto type = std::filesystem::status(directory, error).type();
  if (type == std::filesystem::file_type::not_found) {
    status_ = IoError(shown + ": cannot write: the directory '" +
                      directory.string() + "' does not exist");
    return;
  }
  if (type != std::filesystem::file_type::directory) {
    status_ = IoError(shown + ": cannot write: '" + directory.string() +
                      "' is not a " +
                      (error ? "reachable directory (" + error.message() + ")"
                             : std::string("directory")));
    return;
  }
  RemoveStaleTemporaries(directory, base);
  temp_path_ =
      (directory / TemporaryName(base, ::getpid(), temp_counter++)).string();
  // Registered before it exists: a signal from here on removes it.
  temp_slot_ = RegisterTempFile(temp_path_);
  errno = 0;
  file_.open(temp_path_, std::ios::out | std::ios::binary | std::ios::trunc);
  if (!file_.is_open()) {
    const int open_error = errno;
    UnregisterTempFile(temp_slot_);
    temp_slot_ = -1;
    status_ =
        IoError(shown + ": cannot create the temporary file '" + temp_path_ +
                "' (" + StreamFailureReason(open_error) + ")");
    return;
  }
  temp_exists_ = true;
}

void AtomicFileWriter::OpenDirect() {
  direct_ = true;
  errno = 0;
  file_.open(path_, std::ios::out | std::ios::binary);
  if (!file_.is_open()) {
    status_ =
        IoError(path_ + ": cannot open (" + StreamFailureReason(errno) + ")");
  }
}

AtomicFileWriter::~AtomicFileWriter() {
  if (temp_exists_) {
    if (file_.is_open()) file_.close();
    std::remove(temp_path_.c_str());
  }
  UnregisterTempFile(temp_slot_);
}

std::ostream& AtomicFileWriter::stream() {
  if (to_stdout_) return std::cout;
  return file_;
}

Status AtomicFileWriter::Commit() {
  if (!status_.ok()) return status_;
  if (committed_) return Status::Ok();
  if (to_stdout_) {
    errno = 0;
    std::cout.flush();
    if (!std::cout) {
      status_ = IoError("writing to standard output failed (" +
                        StreamFailureReason(errno) + ")");
      return status_;
    }
    committed_ = true;
    return Status::Ok();
  }
  if (direct_) {
    errno = 0;
    file_.flush();
    file_.close();
    if (!file_) {
      status_ = IoError(path_ + ": writing failed (" +
                        StreamFailureReason(errno) + ")");
      return status_;
    }
    committed_ = true;
    return Status::Ok();
  }
  auto fail = [this](const std::string& what, int error) {
    if (file_.is_open()) file_.close();
    std::remove(temp_path_.c_str());
    temp_exists_ = false;
    UnregisterTempFile(temp_slot_);
    temp_slot_ = -1;
    status_ = IoError(path_ + ": " + what + " (" + StreamFailureReason(error) +
                      "); the file was not written");
    return status_;
  };
  errno = 0;
  file_.flush();
  if (!file_) return fail("writing '" + temp_path_ + "' failed", errno);
  errno = 0;
  file_.close();
  if (!file_) return fail("closing '" + temp_path_ + "' failed", errno);
  if (std::rename(temp_path_.c_str(), target_path_.c_str()) != 0) {
    const int error = errno;
    return fail("cannot rename '" + temp_path_ + "' onto " +
                    (target_path_ == path_ ? std::string("it")
                                           : "'" + target_path_ + "'"),
                error);
  }
  temp_exists_ = false;
  UnregisterTempFile(temp_slot_);
  temp_slot_ = -1;
  committed_ = true;
  return Status::Ok();
}

Status WriteFileAtomically(const std::string& path,
                           const std::string& content) {
  AtomicFileWriter writer(path);
  if (!writer.status().ok()) return writer.status();
  writer.stream().write(content.data(),
                        static_cast<std::streamsize>(content.size()));
  return writer.Commit();
}

}  // namespace macrocal
