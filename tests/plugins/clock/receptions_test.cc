// Parsing reception files: exact large timestamps, delays, and bad input
// named by file:line:column.
#include "clock/receptions.h"

#include <gtest/gtest.h>

namespace macrocal::clock {
namespace {

TEST(ParseExactTime, KeepsSubNanosecondDigitsOfTimestampsNear1e13) {
  Result<ExactTime> a = ParseExactTime("9999999999999.123456", "f:2:3", "time");
  ASSERT_TRUE(a.ok()) << a.status().message();
  EXPECT_EQ(a->whole, 9999999999999);
  EXPECT_NEAR(a->fraction, 0.123456, 1e-15);
  Result<ExactTime> b = ParseExactTime("9999999999998.999999", "f:2:3", "time");
  ASSERT_TRUE(b.ok());
  // One double would round both to a multiple of 2^-9 ns ≈ 0.002 ns.
  EXPECT_NEAR(a->Minus(*b), 0.123457, 1e-12);
  const double via_double = 9999999999999.123456 - 9999999999998.999999;
  EXPECT_GT(std::abs(via_double - 0.123457), 1e-5);
}

TEST(ParseExactTime, SignsExponentsAndErrors) {
  Result<ExactTime> n = ParseExactTime("-2.25", "w", "time");
  ASSERT_TRUE(n.ok());
  EXPECT_EQ(n->whole, -3);
  EXPECT_DOUBLE_EQ(n->fraction, 0.75);
  Result<ExactTime> e = ParseExactTime("1.5e3", "w", "time");
  ASSERT_TRUE(e.ok());
  EXPECT_EQ(e->whole, 1500);
  EXPECT_EQ(e->fraction, 0.0);
  Result<ExactTime> dot = ParseExactTime(".5", "w", "time");
  ASSERT_TRUE(dot.ok());
  EXPECT_EQ(dot->whole, 0);
  for (const char* bad :
       {"", "12a", "1.2.3", "-", ".", "nan", "1234567890123456789012"}) {
    Result<ExactTime> r = ParseExactTime(bad, "file.csv:4:3 (time)", "time");
    ASSERT_FALSE(r.ok()) << bad;
    EXPECT_EQ(r.status().code(), StatusCode::kInvalidInput);
    EXPECT_NE(r.status().message().find("file.csv:4:3 (time)"),
              std::string::npos)
        << r.status().message();
  }
}

TEST(ExactTime, PlusRenormalises) {
  const ExactTime t{100, 0.25};
  const ExactTime u = t.Plus(-0.5);
  EXPECT_EQ(u.whole, 99);
  EXPECT_DOUBLE_EQ(u.fraction, 0.75);
  const ExactTime v = t.Plus(1234.875);
  EXPECT_EQ(v.whole, 1335);
  EXPECT_DOUBLE_EQ(v.fraction, 0.125);
}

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
  EXPECT_EQ(r->time[0].whole, 8605078022);
  EXPECT_NEAR(r->time[0].fraction, 0.73, 1e-9);
  EXPECT_NEAR(r->time[1].Minus(r->time[0]), 8605380494.960 - 8605078022.73,
              1e-5);
  EXPECT_DOUBLE_EQ(r->weight_of(1), 2.0);
  EXPECT_NEAR(r->truth[2].fraction, 0.5, 0);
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
  ExpectError("event,receiver\ne1,a\n", "rx.csv:1", "missing column 'time'");
  ExpectError("event,receiver,time\ne1,,1\n", "rx.csv:2:2", "empty receiver");
  ExpectError("event,receiver,time\ne1,a,1\ne2,b,2\n", "rx.csv",
              "no event is heard by two receivers");
}

}  // namespace
}  // namespace macrocal::clock
