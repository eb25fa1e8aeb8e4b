// Number formatting (number_format.h): std::to_chars and printf's %g / %f.
#include "macrocal/number_format.h"

#include <charconv>
#include <cstdio>
#include <string>

namespace macrocal {
namespace {

// printf of one double with a precision; any length (a %f of 1e300 has 300
// digits).
std::string PrintWithPrecision(const char* format, int precision, double v) {
  char buffer[64];
  const int n = std::snprintf(buffer, sizeof(buffer), format, precision, v);
  if (n < 0) return std::string();
  if (static_cast<size_t>(n) < sizeof(buffer)) {
    return std::string(buffer, static_cast<size_t>(n));
  }
  std::string out(static_cast<size_t>(n), '\0');
  std::snprintf(out.data(), out.size() + 1, format, precision, v);
  return out;
}

}  // namespace

std::string FormatShortest(double v) {
  // The longest shortest form of a double is 24 characters
  // ("-2.2250738585072014e-308").
  char buffer[32];
  const auto [end, ec] = std::to_chars(buffer, buffer + sizeof(buffer), v);
  return std::string(buffer, end);
}

std::string FormatSignificant(double v, int digits) {
  return PrintWithPrecision("%.*g", digits, v);
}

std::string FormatFixed(double v, int decimals) {
  return PrintWithPrecision("%.*f", decimals, v);
}

}  // namespace macrocal
