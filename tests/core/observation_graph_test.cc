// ObservationGraph: connected components, degrees and partners per role,
// row masks and extra edges.
#include "macrocal/observation_graph.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>
#include <utility>
#include <vector>

#include "macrocal/observations.h"

namespace macrocal {
namespace {

using ::testing::ElementsAre;

void AddRow(PairObservations* obs, const std::string& s, const std::string& t) {
  obs->source.push_back(obs->devices.Intern(s));
  obs->target.push_back(obs->devices.Intern(t));
  obs->value.push_back(1.0);
  obs->input_row.push_back(obs->size() - 1);
}

// Two directed triangles a→b→c→a and d→e→f→d plus an isolated device g. The
// devices are interned interleaved, so component numbering (by first device)
// differs from triangle order: a=0 d=1 b=2 g=3 e=4 c=5 f=6.
class TwoTrianglesTest : public ::testing::Test {
 protected:
  void SetUp() override {
    for (const char* id : {"a", "d", "b", "g", "e", "c", "f"}) {
      obs_.devices.Intern(id);
    }
    AddRow(&obs_, "a", "b");  // row 0
    AddRow(&obs_, "b", "c");  // row 1
    AddRow(&obs_, "c", "a");  // row 2
    AddRow(&obs_, "d", "e");  // row 3
    AddRow(&obs_, "e", "f");  // row 4
    AddRow(&obs_, "f", "d");  // row 5
    AddRow(&obs_, "a", "b");  // row 6: repeated measurement
    AddRow(&obs_, "a", "b");  // row 7: repeated measurement
    AddRow(&obs_, "a", "c");  // row 8: a second partner for a
    ASSERT_EQ(obs_.devices.size(), 7);
  }
  int32_t Id(const char* name) const { return obs_.devices.Find(name); }

  PairObservations obs_;
};

TEST_F(TwoTrianglesTest, ComponentsAreNumberedByTheirFirstDevice) {
  const ObservationGraph g(obs_);
  EXPECT_EQ(g.num_devices(), 7);
  ASSERT_EQ(g.num_components(), 3);
  //                                  a  d  b  g  e  c  f
  EXPECT_THAT(g.component(), ElementsAre(0, 1, 0, 2, 1, 0, 1));
  const auto components = g.Components();
  ASSERT_EQ(components.size(), 3u);
  EXPECT_THAT(components[0], ElementsAre(Id("a"), Id("b"), Id("c")));
  EXPECT_THAT(components[1], ElementsAre(Id("d"), Id("e"), Id("f")));
  EXPECT_THAT(components[2], ElementsAre(Id("g")));
}

TEST_F(TwoTrianglesTest, DegreesCountEveryRowPerRole) {
  const ObservationGraph g(obs_);
  // a transmits in rows 0, 6, 7, 8; receives in row 2.
  EXPECT_EQ(g.degree(Id("a"), 0), 4);
  EXPECT_EQ(g.degree(Id("a"), 1), 1);
  EXPECT_EQ(g.degree(Id("b"), 0), 1);
  EXPECT_EQ(g.degree(Id("b"), 1), 3);
  EXPECT_EQ(g.degree(Id("c"), 0), 1);
  EXPECT_EQ(g.degree(Id("c"), 1), 2);
  for (const char* id : {"d", "e", "f"}) {
    EXPECT_EQ(g.degree(Id(id), 0), 1) << id;
    EXPECT_EQ(g.degree(Id(id), 1), 1) << id;
  }
  EXPECT_EQ(g.degree(Id("g"), 0), 0);
  EXPECT_EQ(g.degree(Id("g"), 1), 0);
  int64_t total[2] = {0, 0};
  for (int32_t d = 0; d < g.num_devices(); ++d) {
    for (int role = 0; role < 2; ++role) total[role] += g.degree(d, role);
  }
  EXPECT_EQ(total[0], obs_.size());
  EXPECT_EQ(total[1], obs_.size());
}

TEST_F(TwoTrianglesTest, PartnersCountDistinctDevicesPerRole) {
  const ObservationGraph g(obs_);
  EXPECT_EQ(g.partners(Id("a"), 0), 2);  // b (three times) and c
  EXPECT_EQ(g.partners(Id("a"), 1), 1);  // c
  EXPECT_EQ(g.partners(Id("b"), 0), 1);  // c
  EXPECT_EQ(g.partners(Id("b"), 1), 1);  // a, three rows
  EXPECT_EQ(g.partners(Id("c"), 0), 1);  // a
  EXPECT_EQ(g.partners(Id("c"), 1), 2);  // b and a
  EXPECT_EQ(g.partners(Id("g"), 0), 0);
  EXPECT_EQ(g.partners(Id("g"), 1), 0);
}

TEST_F(TwoTrianglesTest, MaskSelectsRows) {
  // Keep a→b (row 0 and its repeats) and the whole second triangle: c
  // loses every edge and becomes a component of its own.
  std::vector<uint8_t> mask = {1, 0, 0, 1, 1, 1, 1, 0, 0};
  const ObservationGraph g(obs_, mask);
  ASSERT_EQ(g.num_components(), 4);
  //                                  a  d  b  g  e  c  f
  EXPECT_THAT(g.component(), ElementsAre(0, 1, 0, 2, 1, 3, 1));
  EXPECT_EQ(g.degree(Id("a"), 0), 2);  // rows 0 and 6
  EXPECT_EQ(g.degree(Id("a"), 1), 0);
  EXPECT_EQ(g.partners(Id("a"), 0), 1);
  EXPECT_EQ(g.degree(Id("b"), 1), 2);
  EXPECT_EQ(g.degree(Id("b"), 0), 0);
  EXPECT_EQ(g.degree(Id("c"), 0), 0);
  EXPECT_EQ(g.degree(Id("c"), 1), 0);
  EXPECT_EQ(g.partners(Id("c"), 1), 0);
}

TEST_F(TwoTrianglesTest, AllZeroMaskLeavesEveryDeviceAlone) {
  const ObservationGraph g(obs_, std::vector<uint8_t>(obs_.size(), 0));
  EXPECT_EQ(g.num_components(), 7);
  EXPECT_THAT(g.component(), ElementsAre(0, 1, 2, 3, 4, 5, 6));
  for (int32_t d = 0; d < 7; ++d) {
    EXPECT_EQ(g.degree(d, 0), 0);
    EXPECT_EQ(g.degree(d, 1), 0);
  }
}

TEST_F(TwoTrianglesTest, ExtraEdgesJoinComponentsWithoutCountingAsData) {
  const std::vector<std::pair<int32_t, int32_t>> extra = {{Id("f"), Id("b")}};
  const ObservationGraph g(obs_, {}, extra);
  ASSERT_EQ(g.num_components(), 2);
  EXPECT_THAT(g.component(), ElementsAre(0, 0, 0, 1, 0, 0, 0));
  // Degrees and partners come from the observations only.
  EXPECT_EQ(g.degree(Id("f"), 0), 1);
  EXPECT_EQ(g.degree(Id("b"), 1), 3);
  EXPECT_EQ(g.partners(Id("f"), 0), 1);
  EXPECT_EQ(g.partners(Id("b"), 1), 1);

  // Joining the isolated device too leaves a single component.
  const ObservationGraph all(
      obs_, {}, {{Id("f"), Id("b")}, {Id("g"), Id("g")}, {Id("c"), Id("g")}});
  EXPECT_EQ(all.num_components(), 1);
  EXPECT_THAT(all.component(), ElementsAre(0, 0, 0, 0, 0, 0, 0));
  EXPECT_EQ(all.degree(Id("g"), 0), 0);
}

TEST_F(TwoTrianglesTest, ExtraEdgesWorkTogetherWithAMask) {
  // Only row 3 (d→e) is kept; an extra edge ties a to f.
  std::vector<uint8_t> mask(obs_.size(), 0);
  mask[3] = 1;
  const ObservationGraph g(obs_, mask, {{Id("a"), Id("f")}});
  //  a d b g e c f  ->  {a,f} {d,e} {b} {g} {c}
  ASSERT_EQ(g.num_components(), 5);
  EXPECT_THAT(g.component(), ElementsAre(0, 1, 2, 3, 1, 4, 0));
}

TEST(ObservationGraph, NoDevices) {
  PairObservations obs;
  const ObservationGraph g(obs);
  EXPECT_EQ(g.num_devices(), 0);
  EXPECT_EQ(g.num_components(), 0);
  EXPECT_TRUE(g.Components().empty());
}

TEST(ObservationGraph, ReverseDirectionsAreDistinctPartnersButOneComponent) {
  PairObservations obs;
  AddRow(&obs, "x", "y");
  AddRow(&obs, "y", "x");
  AddRow(&obs, "y", "x");
  const ObservationGraph g(obs);
  EXPECT_EQ(g.num_components(), 1);
  EXPECT_EQ(g.partners(0, 0), 1);
  EXPECT_EQ(g.partners(0, 1), 1);
  EXPECT_EQ(g.degree(0, 1), 2);
  EXPECT_EQ(g.degree(1, 0), 2);
}

}  // namespace
}  // namespace macrocal
