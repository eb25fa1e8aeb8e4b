// ExactNumber: a decimal number held as a 64-bit integer part and a
// fraction counted in units of 1e-18, read from text without a double in
// between. Event readings (clock timestamps of 1e18 ns, temperatures) are
// held this way, so that no digit a 64-bit integer keeps is lost.
//
// Precision (the stated precision of event readings). A number is
// whole + atto·1e-18 with whole any int64 and 0 ≤ atto < 1e18: every number
// in [−2^63, 2^63) is held to 1e-18 of the time unit. Reading moves the
// decimal point in the digit string ("1.7000000000000001e18" is the integer
// 1700000000000000100, "1e-3" is 0.001 exactly). Digits beyond the 18th
// after the point are within this precision: they are rounded to the
// nearest 1e-18, ties to even (an error ≤ 5e-19 of the unit, below the
// double precision of any later computation). What cannot be represented is
// refused: an integer part outside int64, after rounding.
#ifndef MACROCAL_EXACT_NUMBER_H_
#define MACROCAL_EXACT_NUMBER_H_

#include <cstdint>
#include <string>
#include <string_view>

#include "macrocal/status.h"

namespace macrocal {

struct ExactNumber {
  // The nearest ExactNumber to a finite double within the int64 range.
  static ExactNumber FromDouble(double v);

  static constexpr int kFractionDigits = 18;
  static constexpr int64_t kAttoPerUnit = 1'000'000'000'000'000'000;

  int64_t whole = 0;
  int64_t atto = 0;  // fraction in units of 1e-18, in [0, kAttoPerUnit)

  double fraction() const { return static_cast<double>(atto) * 1e-18; }
  // The nearest double (rounded once: 1e18 ns is not a double's precision).
  double ToDouble() const {
    return static_cast<double>(static_cast<long double>(whole) +
                               static_cast<long double>(atto) * 1e-18L);
  }
  // (this − other) as a double: the integer parts are subtracted exactly
  // (without overflow), the result is rounded once to a double.
  double Minus(const ExactNumber& other) const;
  double Minus(int64_t other) const { return Minus(ExactNumber{other, 0}); }

  // this + d, to the precision of d (a correction of moderate size).
  ExactNumber Plus(double d) const;

  friend bool operator==(const ExactNumber&, const ExactNumber&) = default;
};

// The number as decimal text that reads back as the same ExactNumber:
// "-12.5", "1700000000000000100", "0.000000000000000001".
std::string FormatExactNumber(const ExactNumber& n);

// *out = a − b exactly; false (and *out unchanged) when its integer part is
// outside int64.
bool Subtract(const ExactNumber& a, const ExactNumber& b, ExactNumber* out);

// Parses a decimal number: optional sign, digits with an optional '.'
// (".5" and "1." included), optional exponent ("e-3", "E+18"); nothing
// else (no spaces, nan, inf or hex). Errors are kInvalidInput naming
// `where` and `what`: not a number, not finite, or out of the int64 range.
Result<ExactNumber> ParseExactNumber(std::string_view text,
                                     const std::string& where,
                                     std::string_view what);

}  // namespace macrocal

#endif  // MACROCAL_EXACT_NUMBER_H_
