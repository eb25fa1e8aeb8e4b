// AssignFolds (by directed pair, seeded, balanced) and CompareMethods on
// noise-free simulated time-of-flight data.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "macrocal/calibration.h"
#include "macrocal/comparison.h"
#include "ranging/tof_model.h"
#include "ranging/tof_simulator.h"

namespace macrocal {
namespace {

using ::testing::HasSubstr;

PairObservations Simulated(ranging::SimulationOptions o) {
  Result<ranging::Simulation> sim = ranging::SimulateTof(o);
  EXPECT_TRUE(sim.ok()) << sim.status().message();
  return ranging::SimulationToObservations(*sim);
}

// The 32-node grid, every ordered pair measured `repeats` times, with the
// rows shuffled so that repeats of a pair are not adjacent.
PairObservations ShuffledCalamari(int repeats) {
  ranging::SimulationOptions o;
  o.repeats = repeats;
  o.seed = 3;
  const PairObservations sorted = Simulated(o);
  PairObservations obs;
  obs.devices = sorted.devices;
  // A fixed permutation: stride coprime with the size.
  const int64_t n = sorted.size();
  int64_t stride = 389;
  while (std::gcd(stride, n) != 1) ++stride;
  for (int64_t k = 0; k < n; ++k) {
    const int64_t i = (k * stride) % n;
    obs.source.push_back(sorted.source[i]);
    obs.target.push_back(sorted.target[i]);
    obs.value.push_back(sorted.value[i]);
    obs.reference.push_back(sorted.reference[i]);
    obs.input_row.push_back(k);
  }
  return obs;
}

TEST(AssignFolds, EveryRepeatOfADirectedPairIsInTheSameFold) {
  const PairObservations obs = ShuffledCalamari(3);
  ASSERT_EQ(obs.size(), 32 * 31 * 3);
  const std::vector<int> fold = AssignFolds(obs, 5, 1);
  ASSERT_EQ(fold.size(), static_cast<size_t>(obs.size()));
  std::map<std::pair<int32_t, int32_t>, int> fold_of_pair;
  std::map<std::pair<int32_t, int32_t>, int> rows_of_pair;
  for (int64_t i = 0; i < obs.size(); ++i) {
    ASSERT_GE(fold[i], 0);
    ASSERT_LT(fold[i], 5);
    const std::pair<int32_t, int32_t> pair = {obs.source[i], obs.target[i]};
    auto [it, inserted] = fold_of_pair.emplace(pair, fold[i]);
    EXPECT_EQ(it->second, fold[i])
        << "pair " << pair.first << "→" << pair.second << " split across folds";
    ++rows_of_pair[pair];
  }
  EXPECT_EQ(fold_of_pair.size(), 32u * 31u);
  for (const auto& [pair, rows] : rows_of_pair) EXPECT_EQ(rows, 3);
}

TEST(AssignFolds, DeterministicForASeedAndDifferentAcrossSeeds) {
  const PairObservations obs = ShuffledCalamari(2);
  const std::vector<int> a = AssignFolds(obs, 5, 42);
  const std::vector<int> b = AssignFolds(obs, 5, 42);
  const std::vector<int> c = AssignFolds(obs, 5, 43);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
  // Different seeds still disagree on many rows, not just a few.
  int64_t differ = 0;
  for (size_t i = 0; i < a.size(); ++i) differ += a[i] != c[i];
  EXPECT_GT(differ, obs.size() / 2);
}

TEST(AssignFolds, FoldsAreBalancedByPair) {
  const PairObservations obs = ShuffledCalamari(2);
  for (int folds : {2, 3, 5, 10}) {
    SCOPED_TRACE("folds = " + std::to_string(folds));
    const std::vector<int> fold = AssignFolds(obs, folds, 7);
    std::vector<std::set<std::pair<int32_t, int32_t>>> pairs(folds);
    for (int64_t i = 0; i < obs.size(); ++i) {
      ASSERT_GE(fold[i], 0);
      ASSERT_LT(fold[i], folds);
      pairs[fold[i]].insert({obs.source[i], obs.target[i]});
    }
    const double expected = 992.0 / folds;
    for (int k = 0; k < folds; ++k) {
      EXPECT_NEAR(static_cast<double>(pairs[k].size()), expected,
                  std::max(1.0, 0.05 * expected))
          << "fold " << k;
    }
  }
}

TEST(AssignFolds, FoldsAreNotContiguousBlocksOfPairs) {
  // Pairs are dealt after a shuffle: the first transmitter's 31 pairs do
  // not all land in one fold.
  ranging::SimulationOptions o;
  const PairObservations obs = Simulated(o);  // sorted by (tx, rx)
  const std::vector<int> fold = AssignFolds(obs, 5, 1);
  std::set<int> first_device_folds;
  for (int64_t i = 0; i < obs.size(); ++i) {
    if (obs.source[i] == 0) first_device_folds.insert(fold[i]);
  }
  EXPECT_GE(first_device_folds.size(), 3u);
}

TEST(AssignFolds, ReversedPairsAreDistinctPairs) {
  // a→b and b→a are different pairs; with many such pairs some land in
  // different folds (the comparison protocol is per directed pair).
  const PairObservations obs = ShuffledCalamari(1);
  const std::vector<int> fold = AssignFolds(obs, 5, 1);
  std::map<std::pair<int32_t, int32_t>, int> fold_of;
  for (int64_t i = 0; i < obs.size(); ++i) {
    fold_of[{obs.source[i], obs.target[i]}] = fold[i];
  }
  int split = 0;
  for (const auto& [pair, f] : fold_of) {
    split += fold_of.at({pair.second, pair.first}) != f;
  }
  EXPECT_GT(split, 0);
}

TEST(AssignFolds, EmptyObservations) {
  EXPECT_TRUE(AssignFolds(PairObservations(), 5, 1).empty());
}

TEST(EliminationOrders, AFitRemembersItsOrderAndTheNextReusesIt) {
  // 6000 devices, 24 000 unknowns: the direct solver orders by nested
  // dissection. The first fit records the order per stage; a fit of a fold
  // (a fifth of the rows dropped) eliminates in that order and gets the
  // answer of a fit that computes its own.
  ranging::SimulationOptions o;
  o.layout = ranging::Layout::kRandom;
  o.devices = 6000;
  o.seed = 4;
  o.noise_cm = 2;
  const PairObservations obs = Simulated(o);
  const ranging::TofModel model{ranging::TofOptions{"cm"}};
  CalibrationOptions options;
  options.uncertainty = UncertaintyMode::kOff;
  EliminationOrders orders;
  options.elimination_orders = &orders;
  Result<CalibrationResult> full = Calibrate(model, obs, options);
  ASSERT_TRUE(full.ok()) << full.status().message();
  ASSERT_EQ(orders.rank.size(), 1u);
  const std::vector<int64_t>& rank = orders.rank.begin()->second;
  EXPECT_GT(
      std::count_if(rank.begin(), rank.end(), [](int64_t r) { return r >= 0; }),
      20000);
  std::vector<uint8_t> keep(obs.size());
  for (int64_t i = 0; i < obs.size(); ++i) keep[i] = i % 5 != 2;
  const PairObservations fold = obs.Subset(keep);
  Result<CalibrationResult> reused = Calibrate(model, fold, options);
  CalibrationOptions fresh_options = options;
  fresh_options.elimination_orders = nullptr;
  Result<CalibrationResult> fresh = Calibrate(model, fold, fresh_options);
  ASSERT_TRUE(reused.ok() && fresh.ok());
  EXPECT_THAT(reused->statistics.backend, HasSubstr("given"));
  EXPECT_THAT(fresh->statistics.backend, HasSubstr("METIS"));
  // Fill comparable to the fold's own nested dissection.
  EXPECT_LT(reused->statistics.factor_nonzeros,
            1.5 * fresh->statistics.factor_nonzeros);
  const std::vector<double>& a = reused->values.raw();
  const std::vector<double>& b = fresh->values.raw();
  ASSERT_EQ(a.size(), b.size());
  for (size_t k = 0; k < a.size(); ++k) {
    EXPECT_NEAR(a[k], b[k], 1e-8 * (1 + std::abs(b[k]))) << "value " << k;
  }
}

class CompareMethodsTest : public ::testing::Test {
 protected:
  // A 4 × 3 grid, every ordered pair twice, no noise: the TOF model is
  // exact for these readings.
  void SetUp() override {
    ranging::SimulationOptions o;
    o.layout = ranging::Layout::kGrid;
    o.grid_x = 4;
    o.grid_y = 3;
    o.repeats = 2;
    o.noise_free = true;
    o.seed = 5;
    obs_ = Simulated(o);
    ASSERT_EQ(obs_.size(), 12 * 11 * 2);
  }
  const MethodComparison* Find(const std::vector<MethodComparison>& rows,
                               Method m) {
    for (const auto& row : rows) {
      if (row.method == m) return &row;
    }
    return nullptr;
  }

  ranging::TofModel model_{ranging::TofOptions{"cm"}};
  PairObservations obs_;
};

TEST_F(CompareMethodsTest, JointIsExactOnNoiseFreeDataAndCoversEverything) {
  ComparisonOptions options;
  options.methods = {Method::kJoint};
  options.folds = 5;
  Result<std::vector<MethodComparison>> r =
      CompareMethods(model_, obs_, options);
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_EQ(r->size(), 1u);
  const MethodComparison& joint = (*r)[0];
  EXPECT_EQ(joint.method, Method::kJoint);
  ASSERT_TRUE(joint.ok) << joint.message;
  EXPECT_EQ(joint.failed_folds, 0);
  EXPECT_EQ(joint.train.total, obs_.size());
  EXPECT_EQ(joint.train.evaluated, obs_.size());
  EXPECT_LT(joint.train.avg_rel_error, 1e-9);
  EXPECT_LT(joint.train.max_abs_error, 1e-7);
  EXPECT_EQ(joint.heldout.total, obs_.size());
  EXPECT_EQ(joint.heldout.evaluated, obs_.size());
  EXPECT_DOUBLE_EQ(joint.heldout.coverage(), 1.0);
  EXPECT_LT(joint.heldout.avg_rel_error, 1e-9);
  EXPECT_LT(joint.heldout.rmse, 1e-7);
  EXPECT_LT(joint.heldout.max_abs_error, 1e-7);
}

TEST_F(CompareMethodsTest, NoneHasTheSameErrorOnTrainingAndHeldOutData) {
  ComparisonOptions options;
  options.methods = {Method::kNone, Method::kJoint};
  Result<std::vector<MethodComparison>> r =
      CompareMethods(model_, obs_, options);
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_EQ(r->size(), 2u);
  EXPECT_EQ((*r)[0].method, Method::kNone);  // in the order asked
  EXPECT_EQ((*r)[1].method, Method::kJoint);
  const MethodComparison& none = (*r)[0];
  ASSERT_TRUE(none.ok) << none.message;
  EXPECT_EQ(none.failed_folds, 0);
  // Uncalibrated devices are far off (start-up delays of ~12 cm each).
  EXPECT_GT(none.train.avg_rel_error, 0.01);
  EXPECT_EQ(none.train.evaluated, obs_.size());
  EXPECT_EQ(none.heldout.evaluated, obs_.size());
  EXPECT_DOUBLE_EQ(none.heldout.avg_rel_error, none.train.avg_rel_error);
  EXPECT_DOUBLE_EQ(none.heldout.rmse, none.train.rmse);
  EXPECT_DOUBLE_EQ(none.heldout.max_abs_error, none.train.max_abs_error);
  EXPECT_DOUBLE_EQ(none.heldout.median_abs_error, none.train.median_abs_error);
  // The joint fit beats doing nothing by orders of magnitude.
  EXPECT_LT((*r)[1].heldout.avg_rel_error, 1e-6 * none.heldout.avg_rel_error);
}

TEST_F(CompareMethodsTest, EveryMethodRunsByDefault) {
  Result<std::vector<MethodComparison>> r =
      CompareMethods(model_, obs_, ComparisonOptions());
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_EQ(r->size(), AllMethods().size());
  for (size_t i = 0; i < r->size(); ++i) {
    EXPECT_EQ((*r)[i].method, AllMethods()[i]);
    EXPECT_TRUE((*r)[i].ok)
        << ToString((*r)[i].method) << ": " << (*r)[i].message;
    EXPECT_EQ((*r)[i].train.total, obs_.size());
  }
  // Any calibration is at least as good as none on the fitted data.
  const MethodComparison* none = Find(*r, Method::kNone);
  ASSERT_NE(none, nullptr);
  for (const auto& row : *r) {
    EXPECT_LE(row.train.rmse, none->train.rmse * (1 + 1e-12))
        << ToString(row.method);
  }
}

TEST_F(CompareMethodsTest, FewerThanTwoFoldsMeansNoHeldOutEvaluation) {
  ComparisonOptions options;
  options.methods = {Method::kJoint};
  options.folds = 1;
  Result<std::vector<MethodComparison>> r =
      CompareMethods(model_, obs_, options);
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_EQ(r->size(), 1u);
  EXPECT_EQ((*r)[0].heldout.total, 0);
  EXPECT_EQ((*r)[0].heldout.evaluated, 0);
  EXPECT_EQ((*r)[0].train.total, obs_.size());
}

TEST_F(CompareMethodsTest, NeedsKnownAnswers) {
  PairObservations no_truth = obs_;
  no_truth.reference.clear();
  Result<std::vector<MethodComparison>> r =
      CompareMethods(model_, no_truth, ComparisonOptions());
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument);
  EXPECT_THAT(r.status().message(), HasSubstr("truth"));
}

}  // namespace
}  // namespace macrocal
