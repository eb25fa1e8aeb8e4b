// Real data: OpenSky ADS-B receptions by GPS-timed ground receivers
// (../shared/data/clock-opensky-mlat, LocaRDS subset). `time` already has the
// propagation delay removed, so the file's `delay` column must not be
// subtracted again (delay_column = none); `raw_time − delay` is the same
// time. What remains is each receiver's bias plus ≈ 200–350 ns noise
// (data README): calibration must beat the uncalibrated clocks on held-out
// events, joint no worse than chained reference broadcasts, and the
// synchronisation error must be at the noise level.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "clock/clock_comparison.h"

namespace macrocal::clock {
namespace {

const std::string kPath =
    std::string(MACROCAL_SHARED_DATA) + "/clock-opensky-mlat/receptions.csv";

Result<Receptions> Load(const nlohmann::json& options) {
  Result<CsvTable> table = CsvTable::ReadFile(kPath);
  if (!table.ok()) return table.status();
  return ReadClockReceptions(options, *table);
}

TEST(OpenSkyMlat, RawTimeMinusDelayIsTheGivenTime) {
  if (!std::filesystem::exists(kPath)) GTEST_SKIP() << kPath << " not found";
  Result<Receptions> a = Load({{"delay_column", "none"}});
  Result<Receptions> b = Load({{"time_column", "raw_time"}});
  ASSERT_TRUE(a.ok()) << a.status().message();
  ASSERT_TRUE(b.ok()) << b.status().message();
  ASSERT_EQ(a->size(), 5735);
  EXPECT_EQ(a->num_events(), 1147);
  EXPECT_EQ(a->receivers.size(), 27);
  // time and delay are written to 3 decimals: they agree to 0.001 ns.
  double worst = 0;
  for (int64_t i = 0; i < a->size(); ++i) {
    worst = std::max(worst, std::abs(a->time[i].Minus(b->time[i])));
  }
  EXPECT_LE(worst, 0.001 + 1e-9);
}

TEST(OpenSkyMlat, HeldOutSynchronisationAtTheNoiseLevel) {
  if (!std::filesystem::exists(kPath)) GTEST_SKIP() << kPath << " not found";
  const nlohmann::json options = {{"delay_column", "none"}, {"skew", false}};
  Result<Receptions> r = Load(options);
  ASSERT_TRUE(r.ok()) << r.status().message();
  auto model = BuildClockModel(options, *r);
  ASSERT_TRUE(model.ok());
  Result<ClockComparison> c = CompareClockStrategies(**model, *r, {});
  ASSERT_TRUE(c.ok()) << c.status().message();
  ASSERT_EQ(c->strategies.size(), 3u);
  const auto& none = c->strategies[0];
  const auto& rbs = c->strategies[1];
  const auto& joint = c->strategies[2];
  ASSERT_TRUE(none.ok && rbs.ok && joint.ok);
  EXPECT_EQ(c->train_events, 574);
  EXPECT_LT(joint.heldout.rms, none.heldout.rms);
  EXPECT_LT(rbs.heldout.rms, none.heldout.rms);
  EXPECT_LE(joint.heldout.mean_abs, rbs.heldout.mean_abs);
  EXPECT_LE(joint.heldout.rms, rbs.heldout.rms * 1.01);
  // Pairs of readings with 200–350 ns noise each: √2 × that, plus outliers.
  EXPECT_GT(joint.heldout.rms, 250);
  EXPECT_LT(joint.heldout.rms, 500);
  // Two connected groups of receivers: a gauge for each.
  EXPECT_EQ(joint.fit.components.size(), 2u);
  // GPS-timed: every fitted offset is within a microsecond.
  for (int32_t d = 0; d < r->receivers.size(); ++d) {
    if (joint.fit.values.usable(d, ClockModel::kOffset)) {
      EXPECT_LT(std::abs(joint.fit.values.value(d, ClockModel::kOffset)), 1000)
          << r->receivers.name(d);
    }
  }
}

}  // namespace
}  // namespace macrocal::clock
