// Support for the fuzz harnesses of the readers (tests/fuzz/README.md).
//
// Each harness is a function of the input bytes that checks properties of
// what a reader returns; it is run by libFuzzer (fuzz_<name>, built with
// MACROCAL_FUZZ=ON) and by the corpus replay test of the normal build. A
// failed property aborts under libFuzzer (so that the input is saved as a
// crash) and throws PropertyFailure under the replay test. An exception
// escaping the library is a failed property: readers return a Status.
#ifndef MACROCAL_TESTS_FUZZ_FUZZ_SUPPORT_H_
#define MACROCAL_TESTS_FUZZ_FUZZ_SUPPORT_H_

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>

#include "macrocal/status.h"

namespace macrocal::fuzz {

using Harness = void (*)(std::string_view data);

// The harnesses, one per reader (their bodies are in <name>_fuzzer.cc).
void FuzzCsvTable(std::string_view data);
void FuzzCsvReader(std::string_view data);
void FuzzInputFile(std::string_view data);
void FuzzPairObservations(std::string_view data);
void FuzzEventObservations(std::string_view data);
void FuzzParameterFile(std::string_view data);
void FuzzConstraints(std::string_view data);
void FuzzExactNumber(std::string_view data);
void FuzzPositions(std::string_view data);

class PropertyFailure : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// false (the default): a failed property prints and aborts; true: it throws
// PropertyFailure.
void SetThrowOnFailure(bool throw_on_failure);
[[noreturn]] void Fail(const char* file, int line, const std::string& what);

// Runs `harness` on the bytes; an exception other than PropertyFailure that
// escapes it fails.
void Run(Harness harness, const uint8_t* data, size_t size);

// Checks that a reader's error names the input: "<name>: ...",
// "<name>:LINE: ..." or "<name>:LINE:COLUMN ..." with LINE within the
// lines of `text` (when not empty) and COLUMN ≥ 1.
void CheckNamesInput(const Status& status, const std::string& name,
                     std::string_view text);

// Splits `data` at the first '\n': the head (without the '\n') and the rest.
std::string_view TakeLine(std::string_view* data);

}  // namespace macrocal::fuzz

#define FUZZ_CHECK(condition, message)                                   \
  do {                                                                   \
    if (!(condition)) {                                                  \
      ::macrocal::fuzz::Fail(                                            \
          __FILE__, __LINE__,                                            \
          std::string("property failed: " #condition ": ") + (message)); \
    }                                                                    \
  } while (0)

// The libFuzzer entry point of a harness (only in the fuzz_<name> targets).
#if defined(MACROCAL_FUZZ_MAIN)
#define MACROCAL_FUZZ_TARGET(harness)                                       \
  extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) { \
    ::macrocal::fuzz::Run(::macrocal::fuzz::harness, data, size);           \
    return 0;                                                               \
  }
#else
#define MACROCAL_FUZZ_TARGET(harness)
#endif

#endif  // MACROCAL_TESTS_FUZZ_FUZZ_SUPPORT_H_
