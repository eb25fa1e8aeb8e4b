// Exact times: a decimal number held as a 64-bit integer part and a
// fraction counted in units of 1e-18, read from text without a double in
// between.
//
// Precision (the clock model's stated precision of its input). A time is
// whole + atto·1e-18 with whole any int64 and 0 ≤ atto < 1e18: every number
// in [−2^63, 2^63) is held to 1e-18 of the time unit. Reading moves the
// decimal point in the digit string ("1.7000000000000001e18" is the integer
// 1700000000000000100, "1e-3" is 0.001 exactly). Digits beyond the 18th
// after the point are within this precision: they are rounded to the
// nearest 1e-18, ties to even (an error ≤ 5e-19 of the unit, below the
// double precision of any later computation). What cannot be represented is
// refused: an integer part outside int64, after rounding.
#ifndef MACROCAL_PLUGINS_CLOCK_EXACT_TIME_H_
#define MACROCAL_PLUGINS_CLOCK_EXACT_TIME_H_

#include <cstdint>
#include <string>
#include <string_view>

#include "macrocal/status.h"

namespace macrocal::clock {

struct ExactTime {
  static constexpr int kFractionDigits = 18;
  static constexpr int64_t kAttoPerUnit = 1'000'000'000'000'000'000;

  int64_t whole = 0;
  int64_t atto = 0;  // fraction in units of 1e-18, in [0, kAttoPerUnit)

  double fraction() const { return static_cast<double>(atto) * 1e-18; }
  // (this − other) as a double: the integer parts are subtracted exactly
  // (without overflow), the result is rounded once to a double.
  double Minus(const ExactTime& other) const;
  double Minus(int64_t other) const { return Minus(ExactTime{other, 0}); }

  friend bool operator==(const ExactTime&, const ExactTime&) = default;
};

// *out = a − b exactly; false (and *out unchanged) when its integer part is
// outside int64.
bool Subtract(const ExactTime& a, const ExactTime& b, ExactTime* out);

// Parses a decimal number: optional sign, digits with an optional '.'
// (".5" and "1." included), optional exponent ("e-3", "E+18"); nothing
// else (no spaces, nan, inf or hex). Errors are kInvalidInput naming
// `where` and `what`: not a number, not finite, or out of the int64 range.
Result<ExactTime> ParseExactTime(std::string_view text,
                                 const std::string& where,
                                 std::string_view what);

}  // namespace macrocal::clock

#endif  // MACROCAL_PLUGINS_CLOCK_EXACT_TIME_H_
