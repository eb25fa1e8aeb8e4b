// ParseExactNumber and FormatExactNumber: what parses is a valid
// ExactNumber close to strtod's reading and formats to text that parses to
// the same number; a plain decimal within int64 always parses; any
// ExactNumber (from the input's bytes) formats and parses back exactly.
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <string>
#include <string_view>

#include "fuzz/fuzz_support.h"
#include "macrocal/exact_number.h"

namespace macrocal::fuzz {
namespace {

// [+-](digits[.digits] | .digits)([eE][+-]digits): the grammar.
bool Grammar(std::string_view s) {
  size_t i = 0;
  const auto digits = [&] {
    const size_t begin = i;
    while (i < s.size() && s[i] >= '0' && s[i] <= '9') ++i;
    return i - begin;
  };
  if (i < s.size() && (s[i] == '+' || s[i] == '-')) ++i;
  size_t mantissa = digits();
  if (i < s.size() && s[i] == '.') {
    ++i;
    mantissa += digits();
  }
  if (mantissa == 0) return false;
  if (i < s.size() && (s[i] == 'e' || s[i] == 'E')) {
    ++i;
    if (i < s.size() && (s[i] == '+' || s[i] == '-')) ++i;
    if (digits() == 0) return false;
  }
  return i == s.size();
}

void RoundTrip(const ExactNumber& n) {
  const std::string text = FormatExactNumber(n);
  Result<ExactNumber> back = ParseExactNumber(text, "format", "number");
  FUZZ_CHECK(back.ok(), "'" + text + "' (" + std::to_string(n.whole) + ", " +
                            std::to_string(n.atto) +
                            ") does not parse: " + back.status().message());
  FUZZ_CHECK(*back == n,
             "'" + text + "' parses as (" + std::to_string(back->whole) + ", " +
                 std::to_string(back->atto) + "), not (" +
                 std::to_string(n.whole) + ", " + std::to_string(n.atto) + ")");
}

}  // namespace

void FuzzExactNumber(std::string_view data) {
  // Any ExactNumber from the first 16 bytes.
  if (data.size() >= 16) {
    ExactNumber n;
    uint64_t atto;
    std::memcpy(&n.whole, data.data(), 8);
    std::memcpy(&atto, data.data() + 8, 8);
    n.atto = static_cast<int64_t>(atto % ExactNumber::kAttoPerUnit);
    RoundTrip(n);
  }
  if (data.size() > 4096) return;
  const std::string where = "fuzz:1:1 (value)";
  Result<ExactNumber> parsed = ParseExactNumber(data, where, "value");
  const std::string text(data);
  const bool grammar = Grammar(data);
  // strtod reads the same grammar; long double keeps 64 bits of mantissa.
  const long double reference =
      grammar ? std::strtold(text.c_str(), nullptr) : 0.0L;
  if (!parsed.ok()) {
    const std::string& m = parsed.status().message();
    FUZZ_CHECK(m.compare(0, where.size() + 2, where + ": ") == 0,
               "the message does not start with where: " + m);
    FUZZ_CHECK(!grammar || std::fabs(reference) >= 9.2e18L,
               "'" + text + "' refused: " + m);
    FUZZ_CHECK(!grammar || m.find("out of range") != std::string::npos,
               "'" + text + "' refused for another reason: " + m);
    return;
  }
  const ExactNumber n = *parsed;
  FUZZ_CHECK(grammar, "'" + text + "' accepted outside the grammar");
  FUZZ_CHECK(n.atto >= 0 && n.atto < ExactNumber::kAttoPerUnit,
             "fraction out of range");
  const long double value = static_cast<long double>(n.whole) +
                            static_cast<long double>(n.atto) * 1e-18L;
  FUZZ_CHECK(
      std::fabs(value - reference) <= 1e-18L + 1e-17L * std::fabs(reference),
      "'" + text + "' parsed as " + FormatExactNumber(n));
  RoundTrip(n);
}

}  // namespace macrocal::fuzz

MACROCAL_FUZZ_TARGET(FuzzExactNumber)
