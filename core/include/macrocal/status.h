// Status and Result<T>: how the library reports data-dependent outcomes.
//
// Every failure that depends on the data (bad input, a device the data cannot
// determine, a singular system, a fit that did not converge) is returned, never
// thrown and never aborted on. A Status carries a code, a message written for
// the person running the program, and optionally the devices concerned.
#ifndef MACROCAL_STATUS_H_
#define MACROCAL_STATUS_H_

#include <optional>
#include <string>
#include <utility>
#include <variant>
#include <vector>

namespace macrocal {

enum class StatusCode {
  kOk = 0,
  kInvalidInput,     // the data or the file is malformed (exit code 2)
  kInvalidArgument,  // a bad option or combination of options (exit code 2)
  kNotFound,         // a file, column or device that does not exist (exit 2)
  kUnidentifiable,   // the data cannot determine what was asked (exit code 1)
  kNumerical,        // the solver failed numerically (exit code 1)
  kIoError,          // a file could not be written (exit code 1)
};

class [[nodiscard]] Status {
 public:
  Status() = default;
  Status(StatusCode code, std::string message,
         std::vector<std::string> devices = {})
      : code_(code),
        message_(std::move(message)),
        devices_(std::move(devices)) {}

  static Status Ok() { return Status(); }

  bool ok() const { return code_ == StatusCode::kOk; }
  StatusCode code() const { return code_; }
  const std::string& message() const { return message_; }
  // The devices the message is about (may be empty).
  const std::vector<std::string>& devices() const { return devices_; }

 private:
  StatusCode code_ = StatusCode::kOk;
  std::string message_;
  std::vector<std::string> devices_;
};

inline Status InvalidInput(std::string message) {
  return Status(StatusCode::kInvalidInput, std::move(message));
}
inline Status InvalidArgument(std::string message) {
  return Status(StatusCode::kInvalidArgument, std::move(message));
}

// A value or the Status explaining why there is none.
template <typename T>
class [[nodiscard]] Result {
 public:
  Result(T value) : value_(std::move(value)) {}  // NOLINT: implicit by design
  Result(Status status) : status_(std::move(status)) {}  // NOLINT

  bool ok() const { return value_.has_value(); }
  const Status& status() const { return status_; }
  T& value() & { return *value_; }
  const T& value() const& { return *value_; }
  T&& value() && { return std::move(*value_); }
  T* operator->() { return &*value_; }
  const T* operator->() const { return &*value_; }
  T& operator*() & { return *value_; }
  const T& operator*() const& { return *value_; }

 private:
  std::optional<T> value_;
  Status status_;
};

}  // namespace macrocal

#endif  // MACROCAL_STATUS_H_
