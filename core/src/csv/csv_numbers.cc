#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <string>
#include <string_view>
#include <system_error>

#include "csv/csv_chars.h"
#include "macrocal/csv_table.h"

namespace macrocal {

using csv_internal::IsBlank;

namespace {

std::string Quoted(std::string_view text) {
  constexpr size_t kMaxShown = 64;
  if (text.size() <= kMaxShown) return "'" + std::string(text) + "'";
  return "'" + std::string(text.substr(0, kMaxShown)) + "...'";
}

}  // namespace

bool TryParseFiniteDouble(std::string_view text, double* value) {
  const char* first = text.data();
  const char* const last = first + text.size();
  if (first == last) return false;
  if (*first == '+') {
    ++first;
    if (first == last || *first == '-') return false;
  }
  const std::from_chars_result result =
      std::from_chars(first, last, *value, std::chars_format::general);
  return result.ec == std::errc() && result.ptr == last &&
         std::isfinite(*value);
}

Result<double> ParseFiniteDouble(std::string_view text,
                                 const std::string& where,
                                 std::string_view what) {
  if (text.empty()) {
    return InvalidInput(where + ": " + std::string(what) + " is empty");
  }
  const char* first = text.data();
  const char* const last = first + text.size();
  bool sign_ok = true;
  if (*first == '+') {
    ++first;
    // from_chars takes no '+' but a '-' of its own; "+-1" is not a number.
    sign_ok = first != last && *first != '-';
  }
  double value = 0.0;
  std::from_chars_result result{first, std::errc::invalid_argument};
  if (sign_ok) {
    result = std::from_chars(first, last, value, std::chars_format::general);
  }
  if (result.ec == std::errc::result_out_of_range && result.ptr == last) {
    // Well-formed but beyond double range. Underflow is a tiny finite value:
    // take strtod's nearest double (0 or a subnormal); overflow is refused.
    const std::string copy(first, last);
    const double nearest = std::strtod(copy.c_str(), nullptr);
    if (std::isinf(nearest)) {
      return InvalidInput(where + ": " + std::string(what) + " " +
                          Quoted(text) +
                          " is not finite (too large for a double)");
    }
    return nearest;
  }
  if (result.ec != std::errc() || result.ptr != last) {
    return InvalidInput(where + ": " + std::string(what) + " " + Quoted(text) +
                        " is not a number");
  }
  if (!std::isfinite(value)) {
    return InvalidInput(where + ": " + std::string(what) + " " + Quoted(text) +
                        " is not finite");
  }
  return value;
}

std::string CsvEscape(std::string_view field) {
  // Quoted when a reader would otherwise split or alter it: a separator, a
  // quote or a line break inside, or spaces/tabs at either end (which an
  // unquoted field loses to trimming).
  const bool needs_quotes =
      field.find_first_of(",\"\r\n") != std::string_view::npos ||
      (!field.empty() && (IsBlank(field.front()) || IsBlank(field.back())));
  if (!needs_quotes) return std::string(field);
  std::string out;
  out.reserve(field.size() + 2);
  out.push_back('"');
  for (char c : field) {
    if (c == '"') out.push_back('"');
    out.push_back(c);
  }
  out.push_back('"');
  return out;
}

}  // namespace macrocal
