// The number formatter gives the bytes of the printf / std::to_chars calls it
// replaced: shortest round trip, %.Ng and %.Nf.
#include "macrocal/number_format.h"

#include <gtest/gtest.h>

#include <charconv>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

namespace macrocal {
namespace {

std::string Printf(const char* format, double v) {
  char buffer[512];
  std::snprintf(buffer, sizeof(buffer), format, v);
  return buffer;
}

TEST(NumberFormat, ShortestReadsBackExactly) {
  EXPECT_EQ(FormatShortest(0.1), "0.1");
  EXPECT_EQ(FormatShortest(30.0), "30");
  EXPECT_EQ(FormatShortest(-0.0), "-0");
  EXPECT_EQ(FormatShortest(1e300), "1e+300");
  EXPECT_EQ(FormatShortest(std::numeric_limits<double>::infinity()), "inf");
  for (double v : {11.156600591586834, -2.2250738585072014e-308,
                   std::numeric_limits<double>::denorm_min(),
                   std::numeric_limits<double>::max(), 1.0 / 3.0}) {
    const std::string text = FormatShortest(v);
    double back = 0;
    std::from_chars(text.data(), text.data() + text.size(), back);
    EXPECT_EQ(back, v) << text;
  }
}

TEST(NumberFormat, SignificantIsPrintfG) {
  EXPECT_EQ(FormatSignificant(11.156600591586834, 6), "11.1566");
  EXPECT_EQ(FormatSignificant(7760.0, 3), "7.76e+03");
  EXPECT_EQ(FormatSignificant(0.5, 4), "0.5");
  for (double v : {0.0, -1.5, 123456789.0, 1e-300, 142.58, 0.0175,
                   std::numeric_limits<double>::quiet_NaN(),
                   -std::numeric_limits<double>::infinity()}) {
    EXPECT_EQ(FormatSignificant(v, 2), Printf("%.2g", v));
    EXPECT_EQ(FormatSignificant(v, 3), Printf("%.3g", v));
    EXPECT_EQ(FormatSignificant(v, 4), Printf("%.4g", v));
    EXPECT_EQ(FormatSignificant(v, 6), Printf("%.6g", v));
  }
}

TEST(NumberFormat, FixedIsPrintfF) {
  EXPECT_EQ(FormatFixed(0.5, 3), "0.500");
  EXPECT_EQ(FormatFixed(0.1773, 1), "0.2");
  EXPECT_EQ(FormatFixed(-12.3456789, 6), Printf("%.6f", -12.3456789));
  // Any length: a %f of 1e300 has 301 digits before the point.
  EXPECT_EQ(FormatFixed(1e300, 3), Printf("%.3f", 1e300));
  EXPECT_EQ(FormatFixed(1e300, 3).size(), 305u);
}

}  // namespace
}  // namespace macrocal
