// Folds over events: every reading of an event lands in one fold (random or
// blocked), blocked folds are contiguous in the order column, and every
// within-event pair is evaluated exactly once on held-out data.
#include "macrocal/event_comparison.h"

#include <gtest/gtest.h>

#include <random>
#include <set>
#include <string>

#include "testing/test_event_models.h"

namespace macrocal {
namespace {

// 40 events, each read by 2–4 of 5 devices; order = the event index
// shuffled (so input order and time order differ).
EventObservations Readings(uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::normal_distribution<double> noise(0, 0.1);
  EventObservations obs;
  for (int d = 0; d < 5; ++d) obs.devices.Intern("d" + std::to_string(d));
  std::vector<int> when(40);
  for (int e = 0; e < 40; ++e) when[e] = e;
  std::shuffle(when.begin(), when.end(), rng);
  for (int e = 0; e < 40; ++e) {
    obs.event_ids.push_back("e" + std::to_string(e));
    int seen = 0;
    for (int d = 0; d < 5; ++d) {
      if (seen >= 2 && u(rng) < 0.4) continue;
      obs.event.push_back(e);
      obs.device.push_back(d);
      obs.value.push_back(
          ExactNumber::FromDouble(100 * e + 3 * d + noise(rng)));
      obs.order.push_back(when[e]);
      obs.input_row.push_back(obs.size());
      ++seen;
    }
  }
  return obs;
}

TEST(EventFolds, AnEventIsNeverSplitAndBlocksFollowTheOrder) {
  const EventObservations obs = Readings(1);
  for (bool blocked : {false, true}) {
    SCOPED_TRACE(blocked ? "blocked" : "random");
    const std::vector<int> fold = AssignEventFolds(obs, 4, 7, blocked);
    ASSERT_EQ(fold.size(), 40u);
    std::set<int> used(fold.begin(), fold.end());
    EXPECT_EQ(used, (std::set<int>{0, 1, 2, 3}));
    if (blocked) {
      // Fold index never decreases along the order column.
      std::vector<std::pair<double, int>> by_time;
      for (int e = 0; e < 40; ++e) {
        for (int64_t i = 0; i < obs.size(); ++i) {
          if (obs.event[i] == e) {
            by_time.push_back({obs.order[i], fold[e]});
            break;
          }
        }
      }
      std::sort(by_time.begin(), by_time.end());
      for (size_t k = 1; k < by_time.size(); ++k) {
        EXPECT_GE(by_time[k].second, by_time[k - 1].second);
      }
    }
  }
}

TEST(EventFolds, EveryWithinEventPairIsHeldOutExactlyOnce) {
  const EventObservations obs = Readings(2);
  int64_t pairs = 0;
  for (const std::vector<int64_t>& event : obs.ByEvent()) {
    pairs += static_cast<int64_t>(event.size() * (event.size() - 1) / 2);
  }
  const testing::ShiftModel model;
  for (bool blocked : {false, true}) {
    EventComparisonOptions o;
    o.methods = {Method::kNone, Method::kJoint};
    o.folds = 4;
    o.blocked = blocked;
    Result<std::vector<EventMethodComparison>> c =
        CompareEventMethods(model, obs, o);
    ASSERT_TRUE(c.ok()) << c.status().message();
    for (const EventMethodComparison& m : *c) {
      EXPECT_EQ(m.heldout.total, pairs) << ToString(m.method);
      EXPECT_EQ(m.train.total, pairs) << ToString(m.method);
    }
  }
}

}  // namespace
}  // namespace macrocal
