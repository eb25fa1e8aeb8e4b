#include "macrocal/atomic_file.h"

#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <string>
#include <system_error>
#include <utility>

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

}  // namespace

AtomicFileWriter::AtomicFileWriter(std::string path) : path_(std::move(path)) {
  if (path_ == "-") {
    to_stdout_ = true;
    return;
  }
  const std::filesystem::path destination(path_);
  const std::string base = destination.filename().string();
  if (base.empty() || base == "." || base == "..") {
    status_ = IoError(path_ + ": cannot write: not a file name");
    return;
  }
  std::filesystem::path directory = destination.parent_path();
  if (directory.empty()) directory = ".";
  std::error_code error;
  const auto type = std::filesystem::status(directory, error).type();
  if (type == std::filesystem::file_type::not_found) {
    status_ = IoError(path_ + ": cannot write: the directory '" +
                      directory.string() + "' does not exist");
    return;
  }
  if (type != std::filesystem::file_type::directory) {
    status_ = IoError(path_ + ": cannot write: '" + directory.string() +
                      "' is not a " +
                      (error ? "reachable directory (" + error.message() + ")"
                             : std::string("directory")));
    return;
  }
  if (std::filesystem::is_directory(destination, error)) {
    status_ = IoError(path_ + ": cannot write: it is a directory");
    return;
  }
  const auto existing = std::filesystem::status(destination, error).type();
  if (existing != std::filesystem::file_type::not_found &&
      existing != std::filesystem::file_type::regular && !error) {
    direct_ = true;
    errno = 0;
    file_.open(path_, std::ios::out | std::ios::binary);
    if (!file_.is_open()) {
      status_ =
          IoError(path_ + ": cannot open (" + StreamFailureReason(errno) + ")");
    }
    return;
  }
  temp_path_ = (directory / ("." + base + ".tmp." + std::to_string(::getpid()) +
                             "." + std::to_string(temp_counter++)))
                   .string();
  errno = 0;
  file_.open(temp_path_, std::ios::out | std::ios::binary | std::ios::trunc);
  if (!file_.is_open()) {
    const int open_error = errno;
    status_ =
        IoError(path_ + ": cannot create the temporary file '" + temp_path_ +
                "' (" + StreamFailureReason(open_error) + ")");
    return;
  }
  temp_exists_ = true;
}

AtomicFileWriter::~AtomicFileWriter() {
  if (temp_exists_) {
    if (file_.is_open()) file_.close();
    std::remove(temp_path_.c_str());
  }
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
  if (std::rename(temp_path_.c_str(), path_.c_str()) != 0) {
    const int error = errno;
    return fail("cannot rename '" + temp_path_ + "' onto it", error);
  }
  temp_exists_ = false;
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
