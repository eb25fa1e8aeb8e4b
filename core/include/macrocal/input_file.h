// Reading an input file whole: the one way every reader of macrocal gets its
// bytes (observation tables, parameter files, hold and prior files).
//
// The path "-" is standard input; the path of a MemoryInput
// (memory_input.h) is its text. Regular files, pipes, FIFOs and character
// devices are read; a directory is refused. Every failure is a Status naming
// the file and the cause (no such file, permission denied, a directory, a
// NUL byte — binary data, not text —, a line or a file over the limits, out
// of memory), never an exception.
//
// Limits. In a stream (standard input, a pipe, a FIFO, a device) a line
// longer than `max_line_bytes` stops the read as soon as it is seen (an
// endless stream such as /dev/zero or `yes` fails at once, not when memory
// runs out); a regular file, whose size is known before it is read, is read
// whole and its lines are left to the parser (CsvTable refuses a record
// over CsvTable::kMaxLineBytes). Any input larger than `max_bytes` is
// refused, by default half of the memory this process may use (physical
// memory, or the address-space or data limit when one is set, whichever is
// smaller).
#ifndef MACROCAL_INPUT_FILE_H_
#define MACROCAL_INPUT_FILE_H_

#include <cstddef>
#include <cstdint>
#include <string>

#include "macrocal/status.h"

namespace macrocal {

struct InputLimits {
  size_t max_line_bytes = 0;  // without the line ending; 0: no limit
  size_t max_bytes = 0;       // 0: DefaultInputByteLimit()
};

// How an input path is named in messages: "standard input" for "-", the
// name of an in-memory input (memory_input.h) for its path.
std::string InputName(const std::string& path);

// The whole content of `path` (see the header comment).
Result<std::string> ReadInputFile(const std::string& path,
                                  const InputLimits& limits = {});

// An input opened for reading: the descriptor (standard input for "-"),
// closed on destruction unless it is standard input.
class InputDescriptor {
 public:
  InputDescriptor() = default;
  InputDescriptor(const InputDescriptor&) = delete;
  InputDescriptor& operator=(const InputDescriptor&) = delete;
  ~InputDescriptor();

  int fd() const { return fd_; }
  bool regular() const { return regular_; }  // a regular file
  uint64_t size() const { return size_; }    // of a regular file, else 0

 private:
  friend Status OpenInput(const std::string& path, InputDescriptor* input);
  int fd_ = -1;
  bool regular_ = false;
  uint64_t size_ = 0;
};

// Opens `path` for reading ("-": standard input); fails as ReadInputFile
// does for a missing or unreadable file or a directory.
Status OpenInput(const std::string& path, InputDescriptor* input);

// Half of the memory this process may use, in bytes.
size_t DefaultInputByteLimit();

}  // namespace macrocal

#endif  // MACROCAL_INPUT_FILE_H_
