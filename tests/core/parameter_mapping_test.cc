// ParameterMapping: fixing, tying, unknown numbering, members and owners.
#include "macrocal/parameter_mapping.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

namespace macrocal {
namespace {

using ::testing::ElementsAre;

std::vector<int64_t> Members(const ParameterMapping& m, int32_t u) {
  return std::vector<int64_t>(m.members_begin(u), m.members_end(u));
}

TEST(ParameterMapping, UntouchedMappingHasOneUnknownPerKeyInKeyOrder) {
  ParameterMapping m(3, 2);
  m.Finalize();
  EXPECT_EQ(m.num_devices(), 3);
  EXPECT_EQ(m.num_slots(), 2);
  ASSERT_EQ(m.num_unknowns(), 6);
  for (int32_t d = 0; d < 3; ++d) {
    for (int s = 0; s < 2; ++s) {
      const int32_t u = m.unknown(d, s);
      EXPECT_EQ(u, d * 2 + s);
      EXPECT_EQ(m.Key(d, s), d * 2 + s);
      EXPECT_THAT(Members(m, u), ElementsAre(m.Key(d, s)));
      EXPECT_EQ(m.owner(u), d);
      EXPECT_EQ(m.fix_reason(d, s), FixReason::kNone);
    }
  }
}

TEST(ParameterMapping, FixedKeysGetNoUnknownAndTheRestAreRenumberedDensely) {
  ParameterMapping m(3, 2);
  m.Fix(0, 1, FixReason::kMethod);
  m.Fix(2, 0, FixReason::kModel);
  m.Finalize();
  ASSERT_EQ(m.num_unknowns(), 4);
  EXPECT_EQ(m.unknown(0, 0), 0);
  EXPECT_EQ(m.unknown(0, 1), -1);
  EXPECT_EQ(m.unknown(1, 0), 1);
  EXPECT_EQ(m.unknown(1, 1), 2);
  EXPECT_EQ(m.unknown(2, 0), -1);
  EXPECT_EQ(m.unknown(2, 1), 3);
  EXPECT_EQ(m.fix_reason(0, 1), FixReason::kMethod);
  EXPECT_EQ(m.fix_reason(2, 0), FixReason::kModel);
  EXPECT_EQ(m.fix_reason(0, 0), FixReason::kNone);
  EXPECT_EQ(m.owner(3), 2);
  EXPECT_THAT(Members(m, 3), ElementsAre(m.Key(2, 1)));
}

TEST(ParameterMapping, ModelReasonTakesPrecedenceOverMethodReason) {
  ParameterMapping m(2, 1);
  m.Fix(0, 0, FixReason::kMethod);
  m.Fix(0, 0, FixReason::kModel);  // upgrades
  m.Fix(1, 0, FixReason::kModel);
  m.Fix(1, 0, FixReason::kMethod);  // does not downgrade
  m.Finalize();
  EXPECT_EQ(m.fix_reason(0, 0), FixReason::kModel);
  EXPECT_EQ(m.fix_reason(1, 0), FixReason::kModel);
  EXPECT_EQ(m.num_unknowns(), 0);
}

TEST(ParameterMapping, RepeatedMethodFixKeepsMethodReason) {
  ParameterMapping m(1, 2);
  m.Fix(0, 0, FixReason::kMethod);
  m.Fix(0, 0, FixReason::kMethod);
  m.Finalize();
  EXPECT_EQ(m.fix_reason(0, 0), FixReason::kMethod);
  EXPECT_EQ(m.fix_reason(0, 1), FixReason::kNone);
  EXPECT_EQ(m.num_unknowns(), 1);
  EXPECT_EQ(m.unknown(0, 1), 0);
}

TEST(ParameterMapping, TiesWithinADeviceShareOneUnknownOwnedByThatDevice) {
  // Slots 0 and 1 tied on every device (one antenna delay for both roles).
  ParameterMapping m(3, 3);
  for (int32_t d = 0; d < 3; ++d) m.Tie(d, 0, d, 1);
  m.Finalize();
  ASSERT_EQ(m.num_unknowns(), 6);
  for (int32_t d = 0; d < 3; ++d) {
    const int32_t u = m.unknown(d, 0);
    EXPECT_EQ(u, 2 * d);  // numbered in order of first member
    EXPECT_EQ(m.unknown(d, 1), u);
    EXPECT_EQ(m.unknown(d, 2), 2 * d + 1);
    EXPECT_EQ(m.owner(u), d);
    EXPECT_THAT(Members(m, u), ElementsAre(m.Key(d, 0), m.Key(d, 1)));
  }
}

TEST(ParameterMapping, TiesAcrossDevicesAreSharedWithOwnerMinusOne) {
  // "uniform": slot 1 of every device tied to slot 1 of device 0.
  ParameterMapping m(4, 2);
  for (int32_t d = 1; d < 4; ++d) m.Tie(0, 1, d, 1);
  m.Finalize();
  ASSERT_EQ(m.num_unknowns(), 5);
  // Keys in order: (0,0)=0 (0,1)=1 (1,0)=2 (1,1)=1 (2,0)=3 ...
  EXPECT_EQ(m.unknown(0, 0), 0);
  EXPECT_EQ(m.unknown(0, 1), 1);
  EXPECT_EQ(m.unknown(1, 0), 2);
  EXPECT_EQ(m.unknown(1, 1), 1);
  EXPECT_EQ(m.unknown(2, 0), 3);
  EXPECT_EQ(m.unknown(2, 1), 1);
  EXPECT_EQ(m.unknown(3, 0), 4);
  EXPECT_EQ(m.unknown(3, 1), 1);
  EXPECT_EQ(m.owner(1), -1);
  EXPECT_EQ(m.owner(0), 0);
  EXPECT_EQ(m.owner(4), 3);
  EXPECT_THAT(Members(m, 1),
              ElementsAre(m.Key(0, 1), m.Key(1, 1), m.Key(2, 1), m.Key(3, 1)));
}

TEST(ParameterMapping, TieIsTransitiveAndOrderIndependent) {
  // (2,0)-(1,0), then (0,0)-(2,0): all three in one class, numbered 0.
  ParameterMapping m(3, 1);
  m.Tie(2, 0, 1, 0);
  m.Tie(0, 0, 2, 0);
  m.Tie(1, 0, 0, 0);  // already tied: no effect
  m.Finalize();
  ASSERT_EQ(m.num_unknowns(), 1);
  for (int32_t d = 0; d < 3; ++d) EXPECT_EQ(m.unknown(d, 0), 0);
  EXPECT_THAT(Members(m, 0), ElementsAre(0, 1, 2));
  EXPECT_EQ(m.owner(0), -1);
}

TEST(ParameterMapping, SelfTieIsHarmless) {
  ParameterMapping m(2, 1);
  m.Tie(1, 0, 1, 0);
  m.Finalize();
  EXPECT_EQ(m.num_unknowns(), 2);
  EXPECT_EQ(m.owner(1), 1);
}

TEST(ParameterMapping, FixingOneMemberFixesTheWholeTiedClass) {
  // Chain (0,0)-(1,0)-(2,0); fix only the middle one. Device 3 stays free.
  ParameterMapping m(4, 2);
  m.Tie(0, 0, 1, 0);
  m.Tie(1, 0, 2, 0);
  m.Fix(1, 0, FixReason::kMethod);
  m.Finalize();
  EXPECT_EQ(m.unknown(0, 0), -1);
  EXPECT_EQ(m.unknown(1, 0), -1);
  EXPECT_EQ(m.unknown(2, 0), -1);
  EXPECT_GE(m.unknown(3, 0), 0);
  ASSERT_EQ(m.num_unknowns(), 5);  // (0,1) (1,1) (2,1) (3,0) (3,1)
  EXPECT_EQ(m.unknown(0, 1), 0);
  EXPECT_EQ(m.unknown(1, 1), 1);
  EXPECT_EQ(m.unknown(2, 1), 2);
  EXPECT_EQ(m.unknown(3, 0), 3);
  EXPECT_EQ(m.unknown(3, 1), 4);
  EXPECT_EQ(m.fix_reason(1, 0), FixReason::kMethod);
}

TEST(ParameterMapping, FixBeforeTieStillPropagates) {
  // The fix is recorded on (2,1) before it is tied to anything.
  ParameterMapping m(3, 2);
  m.Fix(2, 1, FixReason::kModel);
  m.Tie(0, 1, 2, 1);
  m.Tie(0, 0, 0, 1);  // pulls (0,0) into the fixed class too
  m.Finalize();
  EXPECT_EQ(m.unknown(0, 0), -1);
  EXPECT_EQ(m.unknown(0, 1), -1);
  EXPECT_EQ(m.unknown(2, 1), -1);
  EXPECT_EQ(m.num_unknowns(), 3);  // (1,0) (1,1) (2,0)
  EXPECT_EQ(m.unknown(1, 0), 0);
  EXPECT_EQ(m.unknown(1, 1), 1);
  EXPECT_EQ(m.unknown(2, 0), 2);
}

TEST(ParameterMapping, MembersPartitionAllFreeKeys) {
  // A mixed case: shared class, in-device tie, a fixed key.
  ParameterMapping m(5, 3);
  for (int32_t d = 0; d < 5; ++d) m.Tie(d, 0, d, 1);
  for (int32_t d = 1; d < 5; ++d) m.Tie(0, 2, d, 2);
  m.Fix(4, 0, FixReason::kMethod);
  m.Finalize();
  std::vector<int> seen(5 * 3, 0);
  int64_t total = 0;
  for (int32_t u = 0; u < m.num_unknowns(); ++u) {
    const std::vector<int64_t> members = Members(m, u);
    ASSERT_FALSE(members.empty());
    // Members are listed in key order and map back to u.
    for (size_t i = 0; i < members.size(); ++i) {
      if (i > 0) {
        EXPECT_LT(members[i - 1], members[i]);
      }
      const int64_t k = members[i];
      EXPECT_EQ(m.unknown(static_cast<int32_t>(k / 3), static_cast<int>(k % 3)),
                u);
      ++seen[k];
    }
    total += static_cast<int64_t>(members.size());
    // The first member of u is smaller than the first member of u + 1.
    if (u + 1 < m.num_unknowns()) {
      EXPECT_LT(members.front(), *m.members_begin(u + 1));
    }
  }
  EXPECT_EQ(total, 5 * 3 - 2);  // (4,0) and (4,1) fixed
  EXPECT_EQ(seen[m.Key(4, 0)], 0);
  EXPECT_EQ(seen[m.Key(4, 1)], 0);
  // Unknowns: (0,0..1) (0,2 shared) (1,0..1) (2,..) (3,..) = 5.
  EXPECT_EQ(m.num_unknowns(), 5);
  EXPECT_EQ(m.owner(m.unknown(0, 2)), -1);
  EXPECT_EQ(m.owner(m.unknown(3, 0)), 3);
}

TEST(ParameterMapping, EverythingFixedLeavesNoUnknowns) {
  ParameterMapping m(2, 2);
  for (int32_t d = 0; d < 2; ++d) {
    for (int s = 0; s < 2; ++s) m.Fix(d, s, FixReason::kMethod);
  }
  m.Finalize();
  EXPECT_EQ(m.num_unknowns(), 0);
  for (int32_t d = 0; d < 2; ++d) {
    for (int s = 0; s < 2; ++s) EXPECT_EQ(m.unknown(d, s), -1);
  }
}

TEST(ParameterMapping, EmptyMapping) {
  ParameterMapping m(0, 4);
  m.Finalize();
  EXPECT_EQ(m.num_unknowns(), 0);
  EXPECT_EQ(m.num_devices(), 0);
}

TEST(ParameterMapping, FinalizeTwiceGivesTheSameAnswer) {
  ParameterMapping m(3, 2);
  m.Tie(0, 0, 2, 0);
  m.Fix(1, 1, FixReason::kModel);
  m.Finalize();
  std::vector<int32_t> first;
  for (int32_t d = 0; d < 3; ++d) {
    for (int s = 0; s < 2; ++s) first.push_back(m.unknown(d, s));
  }
  m.Finalize();
  std::vector<int32_t> second;
  for (int32_t d = 0; d < 3; ++d) {
    for (int s = 0; s < 2; ++s) second.push_back(m.unknown(d, s));
  }
  EXPECT_EQ(first, second);
  EXPECT_THAT(first, ElementsAre(0, 1, 2, -1, 0, 3));
  EXPECT_THAT(Members(m, 0), ElementsAre(m.Key(0, 0), m.Key(2, 0)));
}

}  // namespace
}  // namespace macrocal
