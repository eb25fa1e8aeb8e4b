// Reading event observations: columns by name, exact readings with a
// subtracted correction, weights, truth and order, and every problem named
// with file:line:column.
#include "macrocal/event_observation_io.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>

namespace macrocal {
namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;

EventColumns Clock() {
  EventColumns c;
  c.device = "receiver";
  c.value = "time";
  c.correction = "delay";
  c.device_kind = "receiver";
  return c;
}

Result<EventObservations> Read(const std::string& text,
                               const EventColumns& columns = Clock()) {
  Result<CsvTable> table = CsvTable::Parse(text, "rx.csv");
  EXPECT_TRUE(table.ok()) << table.status().message();
  return ReadEventObservations(*table, columns);
}

TEST(ReadEventObservations, ReadsEventsReadingsCorrectionsWeightsTruth) {
  Result<EventObservations> obs = Read(
      "event,receiver,time,delay,weight,truth\n"
      "e1,a,1700000000000000100.5,100,2,1700000000000000000\n"
      "e1,b,1.7e18,0.25,1,1700000000000000000\n"
      "e2,a,5,0,1,4\n");
  ASSERT_TRUE(obs.ok()) << obs.status().message();
  EXPECT_EQ(obs->size(), 3);
  EXPECT_EQ(obs->num_events(), 2);
  EXPECT_EQ(obs->devices.size(), 2);
  EXPECT_EQ(FormatExactNumber(obs->value[0]), "1700000000000000000.5");
  EXPECT_EQ(FormatExactNumber(obs->value[1]), "1699999999999999999.75");
  EXPECT_EQ(obs->weight, (std::vector<double>{2, 1, 1}));
  ASSERT_TRUE(obs->has_truth());
  EXPECT_EQ(obs->truth[2].whole, 4);
  EXPECT_EQ(obs->event, (std::vector<int32_t>{0, 0, 1}));
  EXPECT_TRUE(obs->order.empty());
}

TEST(ReadEventObservations, OrderColumn) {
  EventColumns c;
  c.order = "t";
  Result<EventObservations> obs =
      Read("event,device,value,t\nx,a,1,30\nx,b,2,30\ny,a,3,60\n", c);
  ASSERT_TRUE(obs.ok()) << obs.status().message();
  EXPECT_EQ(obs->order, (std::vector<double>{30, 30, 60}));
}

TEST(ReadEventObservations, BadInputNamesFileLineAndColumn) {
  const std::string header = "event,receiver,time\n";
  const auto error = [&](const std::string& rows) {
    Result<EventObservations> obs = Read(header + rows);
    EXPECT_FALSE(obs.ok()) << rows;
    return obs.ok() ? std::string() : obs.status().message();
  };
  EXPECT_THAT(error("e1,a,1\ne1,a,2\n"),
              StartsWith("rx.csv:3:2 (receiver): receiver 'a' is listed twice "
                         "for event 'e1' (first on line 2)"));
  EXPECT_THAT(error("e1,a,1\ne1,b,x\n"),
              StartsWith("rx.csv:3:3 (time): time 'x' is not a number"));
  EXPECT_THAT(error("e1,a,1\ne1,b,99999999999999999999\n"),
              HasSubstr("out of range"));
  EXPECT_THAT(error("e1,a\xff,1\ne1,b,2\n"),
              StartsWith("rx.csv:2:2 (receiver): receiver id 'a\\xff' is not "
                         "valid UTF-8"));
  EXPECT_THAT(error("e1,a,1\ne2,b,2\n"),
              HasSubstr("no event is seen by two receivers"));
  EXPECT_THAT(error("e1,a,-9000000000000000000\ne1,b,9000000000000000000\n"),
              HasSubstr("more than 9223372036854775807 units"));
  Result<CsvTable> t = CsvTable::Parse("event,time\ne,1\n", "m.csv");
  ASSERT_TRUE(t.ok());
  Result<EventObservations> missing = ReadEventObservations(*t, Clock());
  ASSERT_FALSE(missing.ok());
  EXPECT_THAT(missing.status().message(),
              StartsWith("m.csv:1: missing column 'receiver'"));
  EventReadOptions need_truth;
  need_truth.require_truth = true;
  Result<CsvTable> u =
      CsvTable::Parse("event,receiver,time\ne,a,1\ne,b,2\n", "u.csv");
  ASSERT_TRUE(u.ok());
  EXPECT_THAT(ReadEventObservations(*u, Clock(), need_truth).status().message(),
              HasSubstr("missing column 'truth'"));
}

TEST(EventObservations, SubsetOfEventsKeepsIndices) {
  Result<EventObservations> obs =
      Read("event,receiver,time\ne1,a,1\ne1,b,2\ne2,a,3\ne2,c,4\n");
  ASSERT_TRUE(obs.ok());
  const EventObservations second = obs->SubsetOfEvents({0, 1});
  EXPECT_EQ(second.size(), 2);
  EXPECT_EQ(second.devices.size(), 3);
  EXPECT_EQ(second.event, (std::vector<int32_t>{1, 1}));
  EXPECT_EQ(second.input_row, (std::vector<int64_t>{2, 3}));
}

}  // namespace
}  // namespace macrocal
