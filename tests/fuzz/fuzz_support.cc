#include "fuzz/fuzz_support.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <exception>

namespace macrocal::fuzz {
namespace {

bool throw_on_failure_ = false;

bool IsDigit(char c) { return c >= '0' && c <= '9'; }

// Reads the decimal number at text[*i], advancing *i; -1 when none.
int64_t Number(std::string_view text, size_t* i) {
  const size_t begin = *i;
  int64_t n = 0;
  while (*i < text.size() && IsDigit(text[*i]) && *i - begin < 18) {
    n = n * 10 + (text[(*i)++] - '0');
  }
  return *i == begin ? -1 : n;
}

}  // namespace

void SetThrowOnFailure(bool throw_on_failure) {
  throw_on_failure_ = throw_on_failure;
}

void Fail(const char* file, int line, const std::string& what) {
  const std::string message =
      std::string(file) + ":" + std::to_string(line) + ": " + what;
  if (throw_on_failure_) throw PropertyFailure(message);
  std::fprintf(stderr, "%s\n", message.c_str());
  std::fflush(stderr);
  std::abort();
}

void Run(Harness harness, const uint8_t* data, size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  try {
    harness(bytes);
  } catch (const PropertyFailure&) {
    throw;
  } catch (const std::exception& e) {
    Fail(__FILE__, __LINE__,
         std::string("an exception escaped the library: ") + e.what());
  } catch (...) {
    Fail(__FILE__, __LINE__, "an exception of unknown type escaped");
  }
}

void CheckNamesInput(const Status& status, const std::string& name,
                     std::string_view text) {
  const std::string& m = status.message();
  FUZZ_CHECK(!status.ok(), "an error was expected");
  FUZZ_CHECK(m.compare(0, name.size() + 1, name + ":") == 0,
             "the message does not start with the input's name: " + m);
  size_t i = name.size() + 1;
  if (i < m.size() && m[i] == ' ') return;  // about the whole input
  const int64_t line = Number(m, &i);
  FUZZ_CHECK(line >= 1, "no line number after the name: " + m);
  if (!text.empty()) {
    const int64_t lines = 1 + std::count(text.begin(), text.end(), '\n');
    FUZZ_CHECK(line <= lines, "line " + std::to_string(line) +
                                  " beyond the input's " +
                                  std::to_string(lines) + " lines: " + m);
  }
  FUZZ_CHECK(i < m.size() && m[i] == ':', "no ':' after the line: " + m);
  ++i;
  if (i < m.size() && IsDigit(m[i])) {
    const int64_t column = Number(m, &i);
    FUZZ_CHECK(column >= 1, "column 0: " + m);
    FUZZ_CHECK(i < m.size() && (m[i] == ':' || m[i] == ' '),
               "no ':' or ' ' after the column: " + m);
    return;
  }
  FUZZ_CHECK(i < m.size() && m[i] == ' ', "no ' ' after 'line:': " + m);
}

std::string_view TakeLine(std::string_view* data) {
  const size_t newline = data->find('\n');
  std::string_view head = data->substr(0, newline);
  data->remove_prefix(newline == std::string_view::npos ? data->size()
                                                        : newline + 1);
  return head;
}

}  // namespace macrocal::fuzz
