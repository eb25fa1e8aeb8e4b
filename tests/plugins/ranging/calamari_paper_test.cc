// The paper's ordering on the simulated 32-node testbed (Whitehouse & Culler
// 2002, §7): averaged over seeds, the average relative error on the data
// fitted decreases none > uniform > iterative > mean > joint. Forty seeds:
// the iterative method depends on its single reference pair and varies a lot
// from one testbed to the next (as the paper notes, some estimates get worse).
#include <gtest/gtest.h>

#include <map>

#include "macrocal/comparison.h"
#include "ranging/tof_model.h"
#include "ranging/tof_simulator.h"

namespace macrocal::ranging {
namespace {

TEST(CalamariTestbed, PaperOrderingOfMethodsAveragedOverSeeds) {
  TofModel model({"cm"});
  std::map<Method, double> mean_error;
  constexpr int kSeeds = 40;
  for (uint64_t seed = 1; seed <= kSeeds; ++seed) {
    SimulationOptions so;
    so.seed = seed;
    Result<Simulation> sim = SimulateTof(so);
    ASSERT_TRUE(sim.ok());
    ComparisonOptions co;
    co.folds = 0;
    Result<std::vector<MethodComparison>> rows =
        CompareMethods(model, SimulationToObservations(*sim), co);
    ASSERT_TRUE(rows.ok()) << rows.status().message();
    for (const MethodComparison& r : *rows) {
      ASSERT_TRUE(r.ok) << ToString(r.method) << ": " << r.message;
      EXPECT_EQ(r.train.coverage(), 1.0) << ToString(r.method);
      mean_error[r.method] += r.train.avg_rel_error / kSeeds;
    }
  }
  EXPECT_GT(mean_error[Method::kNone], mean_error[Method::kUniform]);
  EXPECT_GT(mean_error[Method::kUniform], mean_error[Method::kIterative]);
  EXPECT_GT(mean_error[Method::kIterative], mean_error[Method::kMean]);
  EXPECT_GT(mean_error[Method::kMean], mean_error[Method::kJoint]);
  // And near the paper's figures (74.6 / 21 / 19.7 / 16.0 / 10.1 %): the
  // simulator's device variation was chosen for that (docs/simulation.md).
  EXPECT_NEAR(mean_error[Method::kNone], 0.746, 0.10);
  EXPECT_NEAR(mean_error[Method::kUniform], 0.21, 0.04);
  EXPECT_NEAR(mean_error[Method::kIterative], 0.197, 0.04);
  EXPECT_NEAR(mean_error[Method::kMean], 0.160, 0.04);
  EXPECT_NEAR(mean_error[Method::kJoint], 0.101, 0.03);
}

}  // namespace
}  // namespace macrocal::ranging
