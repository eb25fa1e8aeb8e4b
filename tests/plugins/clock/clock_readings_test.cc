// Reading reception files with the clock model's columns: exact times,
// delays and truths in any notation, centres from the data, and bad input
// named by file:line:column (the number parser itself: core
// exact_number_test.cc; the reader: core event_observation_io_test.cc).
#include <gtest/gtest.h>

#include "clock/clock_model.h"
#include "macrocal/event_observation_io.h"

namespace macrocal::clock {
namespace {

Result<EventObservations> Read(const std::string& text,
                               const nlohmann::json& options = {}) {
  Result<std::unique_ptr<EventModel>> model = ClockModel::Create(
      options.is_null() ? nlohmann::json::object() : options);
  EXPECT_TRUE(model.ok()) << model.status().message();
  Result<CsvTable> t = CsvTable::Parse(text, "rx.csv");
  if (!t.ok()) return t.status();
  return ReadEventObservations(*t, (*model)->columns());
}

TEST(ClockReadings, DelaysAreSubtractedAndCentresAreMedianIntegers) {
  Result<EventObservations> r = Read(
      "event,receiver,time,delay,weight,truth\n"
      "e1,a,8605378893.865,300871.135,1,8605078022\n"
      "e1,b,8605380495.460,0.5,2,8605078022\n"
      "e2,a,8605379000.000,0,1,8605078100.5\n");
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->size(), 3);
  EXPECT_EQ(r->num_events(), 2);
  EXPECT_EQ(r->devices.size(), 2);
  EXPECT_EQ(r->value[0], (ExactNumber{8605078022, 730000000000000000}));
  EXPECT_DOUBLE_EQ(r->weight_of(1), 2.0);
  EXPECT_EQ(r->truth[2], (ExactNumber{8605078100, 500000000000000000}));
  Result<std::unique_ptr<EventModel>> model =
      ClockModel::Create(nlohmann::json::object());
  ASSERT_TRUE(model.ok());
  Result<nlohmann::json> filled = (*model)->OptionsFromData(*r);
  ASSERT_TRUE(filled.ok()) << filled.status().message();
  EXPECT_EQ((*filled)["centres"]["b"].get<int64_t>(), 8605380494);
  // Without the delay column the raw times are read.
  Result<EventObservations> raw =
      Read("event,receiver,time,delay\ne1,a,10.5,3\ne1,b,11,0\n",
           {{"delay_column", "none"}});
  ASSERT_TRUE(raw.ok()) << raw.status().message();
  EXPECT_EQ(raw->value[0], (ExactNumber{10, 500000000000000000}));
}

void ExpectError(const std::string& text, const std::string& where,
                 const std::string& what) {
  Result<EventObservations> r = Read(text);
  ASSERT_FALSE(r.ok()) << text;
  EXPECT_NE(r.status().message().find(where), std::string::npos)
      << r.status().message();
  EXPECT_NE(r.status().message().find(what), std::string::npos)
      << r.status().message();
}

TEST(ClockReadings, BadInputNamesFileLineAndColumn) {
  ExpectError("event,receiver,time\ne1,a,1\ne1,b,x2\n", "rx.csv:3:3", "x2");
  ExpectError("event,receiver,time\ne1,a,1\ne1,a,2\n", "rx.csv:3:2", "twice");
  ExpectError("event,receiver,time,delay\ne1,a,1,nan\ne1,b,2,0\n", "rx.csv:2:4",
              "nan");
  ExpectError("event,receiver\ne1,a\n", "rx.csv:1", "time");
  ExpectError("event,receiver,time\ne1,,1\n", "rx.csv:2:2", "receiver");
}

TEST(ClockReadings, UnixNanosecondTimesDelaysAndTruthsAreExactInAnyNotation) {
  // The same times as digits and in exponent form; delays subtracted
  // exactly (a double holds 1.7e18 only to 256 ns).
  Result<EventObservations> digits = Read(
      "event,receiver,time,delay,truth\n"
      "e1,a,1700000000000000000,300871.135,1699999999999000000.5\n"
      "e1,b,1700000000000000100.25,1e-3,1699999999999000000.5\n");
  Result<EventObservations> exponents = Read(
      "event,receiver,time,delay,truth\n"
      "e1,a,1.7e18,3.00871135e5,1.6999999999990000005e18\n"
      "e1,b,1.70000000000000010025E+18,0.001,16999999999990000005e-1\n");
  ASSERT_TRUE(digits.ok()) << digits.status().message();
  ASSERT_TRUE(exponents.ok()) << exponents.status().message();
  EXPECT_EQ(digits->value[0],
            (ExactNumber{1699999999999699128, 865000000000000000}));
  EXPECT_EQ(digits->value[1],
            (ExactNumber{1700000000000000100, 249000000000000000}));
  EXPECT_EQ(digits->truth[0],
            (ExactNumber{1699999999999000000, 500000000000000000}));
  for (int i = 0; i < 2; ++i) {
    EXPECT_EQ(exponents->value[i], digits->value[i]) << i;
    EXPECT_EQ(exponents->truth[i], digits->truth[i]) << i;
  }
}

TEST(ClockReadings, RefusesTimesWhoseDifferencesWouldNotFitInt64) {
  // Each time alone is an int64; their difference (what the model forms) is
  // not.
  Result<EventObservations> r = Read(
      "event,receiver,time\ne1,a,-9000000000000000000\n"
      "e1,b,9000000000000000000\n");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("rx.csv:3:3"), std::string::npos)
      << r.status().message();
  // time − delay beyond int64.
  Result<EventObservations> d = Read(
      "event,receiver,time,delay\ne1,a,-9223372036854775808,1\n"
      "e1,b,0,0\n");
  ASSERT_FALSE(d.ok());
  EXPECT_NE(d.status().message().find("rx.csv:2:"), std::string::npos)
      << d.status().message();
}

}  // namespace
}  // namespace macrocal::clock
