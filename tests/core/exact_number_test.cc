// Exact numbers: every notation read by moving the decimal point in the digit
// string, the whole int64 range, rounding only below the stated precision
// (1e-18 of the unit), and everything else refused with its position.
#include "macrocal/exact_number.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace macrocal {
namespace {

constexpr int64_t kMax = std::numeric_limits<int64_t>::max();
constexpr int64_t kMin = std::numeric_limits<int64_t>::min();
constexpr int64_t kHalf = ExactNumber::kAttoPerUnit / 2;

ExactNumber Parse(const char* text) {
  Result<ExactNumber> t = ParseExactNumber(text, "f.csv:2:3 (time)", "time");
  EXPECT_TRUE(t.ok()) << text << ": " << t.status().message();
  return t.ok() ? *t : ExactNumber{-1, -1};
}

void ExpectRefused(const char* text, const char* why) {
  Result<ExactNumber> t = ParseExactNumber(text, "f.csv:4:3 (time)", "time");
  ASSERT_FALSE(t.ok()) << text << " read as " << t->whole << " + " << t->atto
                       << "e-18";
  EXPECT_EQ(t.status().code(), StatusCode::kInvalidInput);
  EXPECT_NE(t.status().message().find("f.csv:4:3 (time)"), std::string::npos)
      << t.status().message();
  EXPECT_NE(t.status().message().find(why), std::string::npos)
      << text << ": " << t.status().message();
}

TEST(ParseExactNumber, KeepsSubNanosecondDigitsOfTimestampsNear1e13) {
  const ExactNumber a = Parse("9999999999999.123456");
  EXPECT_EQ(a, (ExactNumber{9999999999999, 123456000000000000}));
  const ExactNumber b = Parse("9999999999998.999999");
  // One double would round both to a multiple of 2^-9 ns ≈ 0.002 ns.
  EXPECT_NEAR(a.Minus(b), 0.123457, 1e-12);
  const double via_double = 9999999999999.123456 - 9999999999998.999999;
  EXPECT_GT(std::abs(via_double - 0.123457), 1e-5);
}

TEST(ParseExactNumber, AcceptsTheWholeInt64Range) {
  EXPECT_EQ(Parse("1700000000000000000"),
            (ExactNumber{1700000000000000000, 0}));  // 19 digits
  EXPECT_EQ(Parse("9223372036854775807"), (ExactNumber{kMax, 0}));
  EXPECT_EQ(Parse("9223372036854775807.5"), (ExactNumber{kMax, kHalf}));
  EXPECT_EQ(Parse("-9223372036854775808"), (ExactNumber{kMin, 0}));
  EXPECT_EQ(Parse("-9223372036854775807.5"), (ExactNumber{kMin, kHalf}));
  EXPECT_EQ(Parse("+9223372036854775807"), (ExactNumber{kMax, 0}));
  EXPECT_EQ(Parse("0009223372036854775807.000"), (ExactNumber{kMax, 0}));
}

TEST(ParseExactNumber, RefusesIntegerPartsBeyondInt64) {
  for (const char* text :
       {"9223372036854775808", "-9223372036854775809", "-9223372036854775808.5",
        "10000000000000000000", "12345678901234567890", "99999999999999999999",
        "1e19", "9.223372036854775808e18", "-9.223372036854775809e18",
        "1e999999999999999999999",
        // Rounded up to 2^63 by the digits beyond the 18th decimal.
        "9223372036854775807.9999999999999999995"}) {
    ExpectRefused(text, "out of range");
  }
}

TEST(ParseExactNumber, MovesTheDecimalPointOfExponentForms) {
  // Exact in the exponent form: the same integers as the digits.
  EXPECT_EQ(Parse("1.700000000000000100e18"),
            (ExactNumber{1700000000000000100, 0}));
  EXPECT_EQ(Parse("1.7000000000000001e18"),
            (ExactNumber{1700000000000000100, 0}));
  EXPECT_EQ(Parse("17E17"), (ExactNumber{1700000000000000000, 0}));
  EXPECT_EQ(Parse("1700000000000000000123e-3"),
            (ExactNumber{1700000000000000000, 123000000000000000}));
  EXPECT_EQ(Parse("9.223372036854775807e18"), (ExactNumber{kMax, 0}));
  EXPECT_EQ(Parse("-9.223372036854775808e+18"), (ExactNumber{kMin, 0}));
  EXPECT_EQ(Parse("1.5e3"), (ExactNumber{1500, 0}));
  EXPECT_EQ(Parse("125e-1"), (ExactNumber{12, kHalf}));
  EXPECT_EQ(Parse("1e-3"), (ExactNumber{0, 1000000000000000}));
  EXPECT_EQ(Parse("-1e-3"),
            (ExactNumber{-1, ExactNumber::kAttoPerUnit - 1000000000000000}));
  EXPECT_EQ(Parse("1e-18"), (ExactNumber{0, 1}));
  EXPECT_EQ(Parse("0e999999999999"), (ExactNumber{0, 0}));
  // A double would have made these multiples of 256 ns.
  EXPECT_NE(Parse("1.700000000000000100e18").whole,
            static_cast<int64_t>(1.700000000000000100e18));
}

TEST(ParseExactNumber, RoundsOnlyBelowTheStatedPrecisionTiesToEven) {
  // 18 decimals are kept exactly; the 19th and later round to nearest.
  EXPECT_EQ(Parse("0.123456789012345678"),
            (ExactNumber{0, 123456789012345678}));
  EXPECT_EQ(Parse("0.1234567890123456785"),
            (ExactNumber{0, 123456789012345678}));  // tie, even
  EXPECT_EQ(Parse("0.1234567890123456775"),
            (ExactNumber{0, 123456789012345678}));  // tie, to even
  EXPECT_EQ(Parse("0.12345678901234567851"),
            (ExactNumber{0, 123456789012345679}));  // above the tie
  EXPECT_EQ(Parse("0.1234567890123456784999"),
            (ExactNumber{0, 123456789012345678}));
  EXPECT_EQ(Parse("1e-19"), (ExactNumber{0, 0}));
  EXPECT_EQ(Parse("5e-19"), (ExactNumber{0, 0}));
  EXPECT_EQ(Parse("5.000001e-19"), (ExactNumber{0, 1}));
  EXPECT_EQ(Parse("2.5e-18"), (ExactNumber{0, 2}));
  EXPECT_EQ(Parse("3.5e-18"), (ExactNumber{0, 4}));
  EXPECT_EQ(Parse("0.9999999999999999995"), (ExactNumber{1, 0}));
  EXPECT_EQ(Parse("-0.9999999999999999995"), (ExactNumber{-1, 0}));
  EXPECT_EQ(Parse("-1e-30"), (ExactNumber{0, 0}));
  EXPECT_EQ(Parse("3.0087113500000001e-4"),
            (ExactNumber{0, 300871135000000}));  // %.17g of a delay in s
}

TEST(ParseExactNumber, SignsAndShortForms) {
  EXPECT_EQ(Parse("-0.5"), (ExactNumber{-1, kHalf}));
  EXPECT_EQ(Parse("-2.25"), (ExactNumber{-3, 750000000000000000}));
  EXPECT_EQ(Parse("+12"), (ExactNumber{12, 0}));
  EXPECT_EQ(Parse("1."), (ExactNumber{1, 0}));
  EXPECT_EQ(Parse(".5"), (ExactNumber{0, kHalf}));
  EXPECT_EQ(Parse("-.5"), (ExactNumber{-1, kHalf}));
  EXPECT_EQ(Parse("+.5e1"), (ExactNumber{5, 0}));
  EXPECT_EQ(Parse("-0"), (ExactNumber{0, 0}));
  EXPECT_EQ(Parse("-0.000"), (ExactNumber{0, 0}));
}

TEST(ParseExactNumber, RefusesWhatIsNotANumber) {
  ExpectRefused("", "is empty");
  for (const char* text :
       {"1e",  "1e+",  "1E-",   "e5",    ".",   "-",    "+",
        "+-1", "--1",  "1.2.3", "12a",   " 1",  "1 ",   "0x10",
        "1,5", "1e5x", "1d3",   "1e2.5", "..5", "1_000"}) {
    ExpectRefused(text, "is not a number");
  }
  for (const char* text : {"nan", "NaN", "inf", "-inf", "+Infinity"}) {
    ExpectRefused(text, "is not finite");
  }
}

TEST(ExactNumber, MinusIsExactAcrossTheInt64Range) {
  EXPECT_EQ(
      Parse("1700000000000000000.25").Minus(Parse("1699999999999999999.5")),
      0.75);
  EXPECT_EQ(Parse("1700000000000000150").Minus(1700000000000000000), 150.0);
  // 2^64 − 1 does not fit int64; its double is 2^64.
  EXPECT_EQ((ExactNumber{kMax, 0}).Minus(ExactNumber{kMin, 0}), 0x1p64);
  EXPECT_EQ((ExactNumber{kMin, 0}).Minus(ExactNumber{kMax, kHalf}), -0x1p64);
}

TEST(ExactNumber, SubtractIsExactAndRefusesOverflow) {
  ExactNumber out;
  ASSERT_TRUE(
      Subtract(Parse("1700000000000000000.25"), Parse("300871.5"), &out));
  EXPECT_EQ(out, (ExactNumber{1699999999999699128, 750000000000000000}));
  ASSERT_TRUE(Subtract(Parse("-9223372036854775807.5"), Parse("0.5"), &out));
  EXPECT_EQ(out, (ExactNumber{kMin, 0}));
  EXPECT_FALSE(Subtract(Parse("-9223372036854775808"), Parse("0.5"), &out));
  EXPECT_FALSE(Subtract(Parse("9223372036854775807"), Parse("-1"), &out));
  EXPECT_EQ(out, (ExactNumber{kMin, 0})) << "left unchanged";
}

TEST(ExactNumber, FormatReadsBackAsTheSameNumber) {
  for (const char* text :
       {"0", "-12.5", "1700000000000000100", "0.000000000000000001",
        "-0.000000000000000001", "-9223372036854775808",
        "9223372036854775807.999999999999999999", "-2.75",
        "5005477764670.5863"}) {
    const ExactNumber n = Parse(text);
    EXPECT_EQ(FormatExactNumber(n), text);
    EXPECT_EQ(Parse(FormatExactNumber(n).c_str()), n);
  }
}

TEST(ExactNumber, FromDoubleAndPlus) {
  EXPECT_EQ(ExactNumber::FromDouble(-2.75), Parse("-2.75"));
  EXPECT_EQ(ExactNumber::FromDouble(3.0), Parse("3"));
  EXPECT_EQ(Parse("1700000000000000000").Plus(100.25),
            Parse("1700000000000000100.25"));
  EXPECT_EQ(Parse("10.5").Plus(-0.75), Parse("9.75"));
  EXPECT_DOUBLE_EQ(Parse("-2.75").ToDouble(), -2.75);
}

}  // namespace
}  // namespace macrocal
