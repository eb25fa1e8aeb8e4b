#include "macrocal/exact_number.h"

#include <cmath>
#include <limits>
#include <string>

#include "macrocal/device_registry.h"

namespace macrocal {
namespace {

constexpr uint64_t kInt64Max =
    static_cast<uint64_t>(std::numeric_limits<int64_t>::max());
constexpr uint64_t kTwoTo63 = kInt64Max + 1;  // |INT64_MIN|
constexpr int64_t kMaxIntegerDigits = 19;     // 2^63 has 19 digits
// An exponent's magnitude is counted up to this and then saturates: any
// digit string a line can hold is either out of range or rounds to 0 there.
constexpr int64_t kExponentLimit = 1'000'000'000'000;

bool IsDigit(char c) { return c >= '0' && c <= '9'; }

// The digits of the integer and fraction parts as one digit string (the
// point removed): digit k of "12.34" is 1, 2, 3, 4 for k = 0..3.
class DigitString {
 public:
  DigitString(std::string_view integer, std::string_view fraction)
      : integer_(integer), fraction_(fraction) {}
  int64_t size() const {
    return static_cast<int64_t>(integer_.size() + fraction_.size());
  }
  int64_t integer_size() const { return static_cast<int64_t>(integer_.size()); }
  int operator[](int64_t k) const {
    const char c = k < integer_size()
                       ? integer_[static_cast<size_t>(k)]
                       : fraction_[static_cast<size_t>(k - integer_size())];
    return c - '0';
  }

 private:
  std::string_view integer_, fraction_;
};

bool LooksNonFinite(std::string_view rest) {
  if (rest.size() < 3) return false;
  const auto lower = [&](size_t i) {
    const char c = rest[i];
    return c >= 'A' && c <= 'Z' ? static_cast<char>(c - 'A' + 'a') : c;
  };
  const std::string head = {lower(0), lower(1), lower(2)};
  return head == "nan" || head == "inf";
}

}  // namespace

double ExactNumber::Minus(const ExactNumber& other) const {
  int64_t dw = 0;
  // Integers below 2^64 in magnitude are exact in a long double (64-bit
  // mantissa), so even an int64 overflow is subtracted exactly.
  const long double whole_difference =
      __builtin_sub_overflow(whole, other.whole, &dw)
          ? static_cast<long double>(whole) -
                static_cast<long double>(other.whole)
          : static_cast<long double>(dw);
  return static_cast<double>(
      whole_difference + static_cast<long double>(atto - other.atto) * 1e-18L);
}

ExactNumber ExactNumber::FromDouble(double v) {
  const double whole = std::floor(v);
  ExactNumber n{static_cast<int64_t>(whole),
                static_cast<int64_t>(std::llround((v - whole) * 1e18))};
  if (n.atto >= kAttoPerUnit) {
    n.atto -= kAttoPerUnit;
    ++n.whole;
  }
  return n;
}

ExactNumber ExactNumber::Plus(double d) const {
  const double whole_part = std::floor(d);
  const double fraction_part = d - whole_part;  // in [0, 1)
  ExactNumber n{
      whole + static_cast<int64_t>(whole_part),
      atto + static_cast<int64_t>(std::llround(fraction_part * 1e18))};
  while (n.atto >= kAttoPerUnit) {
    n.atto -= kAttoPerUnit;
    ++n.whole;
  }
  return n;
}

std::string FormatExactNumber(const ExactNumber& n) {
  // A negative number with a fraction is −(|whole| − 1) − (1 − fraction).
  const bool negative = n.whole < 0;
  uint64_t integer;
  int64_t atto = n.atto;
  if (!negative) {
    integer = static_cast<uint64_t>(n.whole);
  } else if (atto == 0) {
    integer = 0 - static_cast<uint64_t>(n.whole);
  } else {
    integer = 0 - static_cast<uint64_t>(n.whole) - 1;
    atto = ExactNumber::kAttoPerUnit - atto;
  }
  std::string out = negative ? "-" : "";
  out += std::to_string(integer);
  if (atto != 0) {
    std::string digits = std::to_string(atto);
    digits.insert(
        0, static_cast<size_t>(ExactNumber::kFractionDigits) - digits.size(),
        '0');
    while (digits.back() == '0') digits.pop_back();
    out += "." + digits;
  }
  return out;
}

bool Subtract(const ExactNumber& a, const ExactNumber& b, ExactNumber* out) {
  int64_t atto = a.atto - b.atto;
  int64_t borrow = 0;
  if (atto < 0) {
    atto += ExactNumber::kAttoPerUnit;
    borrow = 1;
  }
  int64_t whole = 0;
  if (__builtin_sub_overflow(a.whole, b.whole, &whole) ||
      __builtin_sub_overflow(whole, borrow, &whole)) {
    return false;
  }
  *out = ExactNumber{whole, atto};
  return true;
}

Result<ExactNumber> ParseExactNumber(std::string_view text,
                                     const std::string& where,
                                     std::string_view what) {
  const auto bad = [&](const std::string& why) -> Status {
    return InvalidInput(where + ": " + std::string(what) + " " +
                        QuotedForMessage(text) + " " + why);
  };
  if (text.empty()) return bad("is empty");
  const size_t n = text.size();
  size_t i = 0;
  bool negative = false;
  if (text[i] == '+' || text[i] == '-') negative = text[i++] == '-';
  const size_t int_begin = i;
  while (i < n && IsDigit(text[i])) ++i;
  const size_t int_end = i;
  size_t frac_begin = i, frac_end = i;
  if (i < n && text[i] == '.') {
    frac_begin = ++i;
    while (i < n && IsDigit(text[i])) ++i;
    frac_end = i;
  }
  if (int_end == int_begin && frac_end == frac_begin) {
    return bad(LooksNonFinite(text.substr(int_begin)) ? "is not finite"
                                                      : "is not a number");
  }
  int64_t exponent = 0;
  if (i < n && (text[i] == 'e' || text[i] == 'E')) {
    ++i;
    bool exponent_negative = false;
    if (i < n && (text[i] == '+' || text[i] == '-')) {
      exponent_negative = text[i++] == '-';
    }
    const size_t exponent_begin = i;
    for (; i < n && IsDigit(text[i]); ++i) {
      if (exponent < kExponentLimit) exponent = exponent * 10 + (text[i] - '0');
    }
    if (i == exponent_begin) {
      return bad("is not a number (an exponent needs digits)");
    }
    if (exponent_negative) exponent = -exponent;
  }
  if (i != n) return bad("is not a number");

  // value = 0.d₀d₁d₂… × 10^point: `point` digits of the digit string lie
  // before the decimal point once the exponent has moved it.
  const DigitString digits(text.substr(int_begin, int_end - int_begin),
                           text.substr(frac_begin, frac_end - frac_begin));
  int64_t first = 0;  // first nonzero digit
  while (first < digits.size() && digits[first] == 0) ++first;
  if (first == digits.size()) return ExactNumber{};  // zero, "-0" included
  int64_t last = digits.size();  // one past the last nonzero digit
  while (digits[last - 1] == 0) --last;
  const int64_t point = digits.integer_size() + exponent;
  const auto digit = [&](int64_t k) {
    return k >= first && k < last ? digits[k] : 0;
  };
  const std::string out_of_range =
      "is out of range: its integer part does not fit a 64-bit integer "
      "(-9223372036854775808 to 9223372036854775807), so it cannot be held "
      "exactly";
  if (point - first > kMaxIntegerDigits) return bad(out_of_range);
  uint64_t integer = 0;  // at most 19 digits: below 2^64
  for (int64_t k = first; k < point; ++k) {
    integer = integer * 10 + static_cast<uint64_t>(digit(k));
  }
  int64_t atto = 0;
  for (int64_t j = 0; j < ExactNumber::kFractionDigits; ++j) {
    atto = atto * 10 + digit(point + j);
  }
  // Digits beyond the 18th after the point: to the nearest, ties to even.
  const int64_t rounding_digit = point + ExactNumber::kFractionDigits;
  const int rounding = digit(rounding_digit);
  const bool more = last - 1 > rounding_digit;  // a nonzero digit after it
  if (rounding > 5 || (rounding == 5 && (more || (atto & 1) != 0))) {
    if (++atto == ExactNumber::kAttoPerUnit) {
      atto = 0;
      ++integer;  // ≤ 10^19 < 2^64
    }
  }
  if (!negative) {
    if (integer > kInt64Max) return bad(out_of_range);
    return ExactNumber{static_cast<int64_t>(integer), atto};
  }
  if (atto == 0) {
    if (integer > kTwoTo63) return bad(out_of_range);
    if (integer == kTwoTo63) {
      return ExactNumber{std::numeric_limits<int64_t>::min(), 0};
    }
    return ExactNumber{-static_cast<int64_t>(integer), 0};
  }
  // −(I + f) = −(I + 1) + (1 − f), which needs I + 1 ≤ 2^63.
  if (integer >= kTwoTo63) return bad(out_of_range);
  return ExactNumber{-static_cast<int64_t>(integer) - 1,
                     ExactNumber::kAttoPerUnit - atto};
}

}  // namespace macrocal
