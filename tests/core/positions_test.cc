// The positions file of fit --positions (positions.h): read with every
// problem at file:line:column, written by --positions-out so that it reads
// back as anchors.
#include "macrocal/positions.h"

#include <gtest/gtest.h>

#include <string>

namespace macrocal {
namespace {

Result<KnownPositions> Parse(const std::string& text) {
  Result<CsvTable> table = CsvTable::Parse(text, "pos.csv");
  if (!table.ok()) return table.status();
  return ParsePositions(*table);
}

std::string Error(const std::string& text) {
  Result<KnownPositions> r = Parse(text);
  EXPECT_FALSE(r.ok()) << text;
  EXPECT_EQ(r.status().code(), StatusCode::kInvalidInput);
  return r.status().message();
}

TEST(Positions, ReadsTwoAndThreeDimensionsIgnoringOtherColumns) {
  Result<KnownPositions> two = Parse("id2,device,y,x\n9,a,2,1\n9,b,4,3\n");
  ASSERT_TRUE(two.ok()) << two.status().message();
  EXPECT_EQ(two->dimension, 2);
  EXPECT_EQ(two->device, (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(two->coordinates, (std::vector<double>{1, 2, 3, 4}));
  EXPECT_EQ(two->line, (std::vector<int64_t>{2, 3}));
  Result<KnownPositions> three = Parse("device,x,y,z\na,1,2,-3.5\n");
  ASSERT_TRUE(three.ok());
  EXPECT_EQ(three->dimension, 3);
  EXPECT_EQ(three->coordinate(0, 2), -3.5);
}

TEST(Positions, ProblemsNameFileLineAndColumn) {
  EXPECT_EQ(Error("device,x\na,1\n").find("pos.csv:1: missing column 'y'"), 0u);
  EXPECT_NE(Error("device,x,y\na,1,2\nb,3,4\na,5,6\n")
                .find("pos.csv:4:1 (device): device 'a' is listed twice "
                      "(first on line 2)"),
            std::string::npos);
  EXPECT_NE(Error("device,x,y\na,1,\n").find("pos.csv:2:3 (y): y is empty"),
            std::string::npos);
  EXPECT_NE(Error("device,x,y\na,one,2\n")
                .find("pos.csv:2:2 (x): x 'one' is not a number"),
            std::string::npos);
  EXPECT_NE(Error("device,x,y\na,1,1e151\n").find("beyond ±1e150"),
            std::string::npos);
  EXPECT_NE(Error("device,x,y\na,1,inf\n").find("pos.csv:2:3 (y)"),
            std::string::npos);
  EXPECT_NE(Error("device,x,y,z\na,1,2,\n").find("pos.csv:2:4 (z): z is empty"),
            std::string::npos);
}

TEST(Positions, WrittenEstimatesReadBackAsAnchors) {
  DeviceRegistry devices;
  devices.Intern("a");
  devices.Intern("b,c");
  devices.Intern("lost");
  PositionEstimates e;
  e.dimension = 2;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  e.position = {0, 0, 1.5, -2, nan, nan};
  e.sigma = {0, 0, 0.25, 0.5, nan, nan};
  e.status = {PositionStatus::kAnchor, PositionStatus::kEstimated,
              PositionStatus::kUnidentified};
  const std::string csv = PositionsCsv(e, devices);
  EXPECT_EQ(csv,
            "device,x,y,sigma_x,sigma_y,status\n"
            "a,0,0,0,0,anchor\n"
            "\"b,c\",1.5,-2,0.25,0.5,estimated\n"
            "lost,,,,,unidentified\n");
  // It reads back as anchors; the unidentified device is left out.
  Result<KnownPositions> back = Parse(csv);
  ASSERT_TRUE(back.ok()) << back.status().message();
  EXPECT_EQ(back->device, (std::vector<std::string>{"a", "b,c"}));
  EXPECT_EQ(back->coordinates, (std::vector<double>{0, 0, 1.5, -2}));
}

}  // namespace
}  // namespace macrocal
