// In-memory inputs: text held under a name, which every reader of macrocal
// reads as if it were a file (observation tables, parameter files, hold and
// prior files, anchors, positions), so that a front end holding its data in
// memory (the Python package's DataFrames) gets the same validation and the
// same messages as the command line, with the name in place of a file name:
// "DataFrame:3:5: ...".
//
// A MemoryInput registers its text for as long as it lives; its path() is
// what a request takes as a file path (FitRequest::input, ApplyRequest::
// params, ConstraintSources::hold_file, ...). That path begins with a NUL
// character, so it is never the path of a file. InputName (input_file.h)
// gives its name, and OpenInput serves its text from an anonymous in-memory
// file (memfd_create), which ReadInputFile and CsvReader read like any
// regular file. Registration is thread-safe; a path whose input has been
// destroyed is "no such file".
#ifndef MACROCAL_MEMORY_INPUT_H_
#define MACROCAL_MEMORY_INPUT_H_

#include <memory>
#include <string>

#include "macrocal/status.h"

namespace macrocal {

class MemoryInput {
 public:
  // `name` is how messages call it (e.g. "DataFrame"); any text.
  MemoryInput(std::string name, std::string text);
  MemoryInput(const MemoryInput&) = delete;
  MemoryInput& operator=(const MemoryInput&) = delete;
  ~MemoryInput();

  const std::string& path() const { return path_; }
  const std::string& name() const { return name_; }

 private:
  std::string path_;
  std::string name_;
};

// Whether `path` is the path of a MemoryInput (alive or not).
bool IsMemoryInputPath(const std::string& path);
// Its name (the text after the path's prefix); `path` itself otherwise.
std::string MemoryInputName(const std::string& path);
// Its text, or nullptr when no MemoryInput of that path is alive. The text
// stays valid while the returned pointer is held.
std::shared_ptr<const std::string> MemoryInputText(const std::string& path);

}  // namespace macrocal

#endif  // MACROCAL_MEMORY_INPUT_H_
