// Reading reception files: exact times, delays and truths in any notation,
// and bad input named by file:line:column (the number parser itself:
// exact_time_test.cc).
#include "clock/receptions.h"

#include <gtest/gtest.h>

namespace macrocal::clock {
namespace {

Result<Receptions> Read(const std::string& text) {
  Result<CsvTable> t = CsvTable::Parse(text, "rx.csv");
  if (!t.ok()) return t.status();
  return ReadReceptions(*t);
}

TEST(ReadReceptions, ReadsEventsDelaysWeightsAndTruth) {
  Result<Receptions> r = Read(
      "event,receiver,time,delay,weight,truth\n"
      "e1,a,8605378893.865,300871.135,1,8605078022\n"
      "e1,b,8605380495.460,0.5,2,8605078022\n"
      "e2,a,8605379000.000,0,1,8605078100.5\n");
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->size(), 3);
  EXPECT_EQ(r->num_events(), 2);
  EXPECT_EQ(r->receivers.size(), 2);
  EXPECT_EQ(r->time[0], (ExactNumber{8605078022, 730000000000000000}));
  EXPECT_NEAR(r->time[1].Minus(r->time[0]), 8605380494.960 - 8605078022.73,
              1e-5);
  EXPECT_DOUBLE_EQ(r->weight_of(1), 2.0);
  EXPECT_EQ(r->truth[2], (ExactNumber{8605078100, 500000000000000000}));
  const auto centres = MedianCentres(*r);
  EXPECT_EQ(centres[1], 8605380494);
}

void ExpectError(const std::string& text, const std::string& where,
                 const std::string& what) {
  Result<Receptions> r = Read(text);
  ASSERT_FALSE(r.ok()) << text;
  EXPECT_NE(r.status().message().find(where), std::string::npos)
      << r.status().message();
  EXPECT_NE(r.status().message().find(what), std::string::npos)
      << r.status().message();
}

TEST(ReadReceptions, BadInputNamesFileLineAndColumn) {
  ExpectError("event,receiver,time\ne1,a,1\ne1,b,x2\n", "rx.csv:3:3", "x2");
  ExpectError("event,receiver,time\ne1,a,1\ne1,a,2\n", "rx.csv:3:2",
              "listed twice");
  ExpectError("event,receiver,time,weight\ne1,a,1,1\ne1,b,2,0\n", "rx.csv:3:4",
              "must be > 0");
  ExpectError("event,receiver,time,delay\ne1,a,1,nan\ne1,b,2,0\n", "rx.csv:2:4",
              "not finite");
  ExpectError("event,receiver,time,truth\ne1,a,1,2\ne1,b,2,1e20\n",
              "rx.csv:3:4", "out of range");
  ExpectError("event,receiver\ne1,a\n", "rx.csv:1", "missing column 'time'");
  ExpectError("event,receiver,time\ne1,,1\n", "rx.csv:2:2", "empty receiver");
  ExpectError("event,receiver,time\ne1,a,1\ne2,b,2\n", "rx.csv",
              "no event is heard by two receivers");
}

TEST(ReadReceptions, UnixNanosecondTimesDelaysAndTruthsAreExactInAnyNotation) {
  // The same times as digits and in exponent form; delays subtracted
  // exactly (a double holds 1.7e18 only to 256 ns).
  Result<Receptions> digits = Read(
      "event,receiver,time,delay,truth\n"
      "e1,a,1700000000000000000,300871.135,1699999999999000000.5\n"
      "e1,b,1700000000000000100.25,1e-3,1699999999999000000.5\n");
  Result<Receptions> exponents = Read(
      "event,receiver,time,delay,truth\n"
      "e1,a,1.7e18,3.00871135e5,1.6999999999990000005e18\n"
      "e1,b,1.70000000000000010025E+18,0.001,16999999999990000005e-1\n");
  ASSERT_TRUE(digits.ok()) << digits.status().message();
  ASSERT_TRUE(exponents.ok()) << exponents.status().message();
  EXPECT_EQ(digits->time[0],
            (ExactNumber{1699999999999699128, 865000000000000000}));
  EXPECT_EQ(digits->time[1],
            (ExactNumber{1700000000000000100, 249000000000000000}));
  EXPECT_EQ(digits->truth[0],
            (ExactNumber{1699999999999000000, 500000000000000000}));
  for (int i = 0; i < 2; ++i) {
    EXPECT_EQ(exponents->time[i], digits->time[i]) << i;
    EXPECT_EQ(exponents->truth[i], digits->truth[i]) << i;
  }
  EXPECT_EQ(MedianCentres(*digits)[1], 1700000000000000100);
}

TEST(ReadReceptions, RefusesTimesWhoseDifferencesWouldNotFitInt64) {
  // Each time alone is an int64; their difference (what the model forms) is
  // not.
  ExpectError(
      "event,receiver,time\ne1,a,-9000000000000000000\n"
      "e1,b,9000000000000000000\n",
      "rx.csv:3:3", "away from the time or truth on line 2");
  ExpectError("event,receiver,time,truth\ne1,a,-5e18,0\ne1,b,0,5e18\n",
              "rx.csv:3:4", "away from the time or truth on line 2");
  // time − delay beyond int64.
  ExpectError(
      "event,receiver,time,delay\ne1,a,-9223372036854775808,1\n"
      "e1,b,0,0\n",
      "rx.csv:2:4", "minus delay");
}

}  // namespace
}  // namespace macrocal::clock
