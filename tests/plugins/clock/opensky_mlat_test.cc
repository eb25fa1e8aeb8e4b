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

#include "clock/clock_model.h"
#include "macrocal/event_comparison.h"
#include "macrocal/event_fit.h"
#include "macrocal/event_observation_io.h"

namespace macrocal::clock {
namespace {

const std::string kPath =
    std::string(MACROCAL_SHARED_DATA) + "/clock-opensky-mlat/receptions.csv";

struct Loaded {
  std::unique_ptr<EventModel> model;
  EventObservations obs;
};

Result<Loaded> Load(const nlohmann::json& options) {
  Result<CsvTable> table = CsvTable::ReadFile(kPath);
  if (!table.ok()) return table.status();
  Result<std::unique_ptr<EventModel>> bare = ClockModel::Create(options);
  if (!bare.ok()) return bare.status();
  Result<EventObservations> obs =
      ReadEventObservations(*table, (*bare)->columns());
  if (!obs.ok()) return obs.status();
  Result<nlohmann::json> filled = (*bare)->OptionsFromData(*obs);
  if (!filled.ok()) return filled.status();
  Result<std::unique_ptr<EventModel>> model = ClockModel::Create(*filled);
  if (!model.ok()) return model.status();
  return Loaded{std::move(model).value(), std::move(obs).value()};
}

TEST(OpenSkyMlat, RawTimeMinusDelayIsTheGivenTime) {
  if (!std::filesystem::exists(kPath)) GTEST_SKIP() << kPath << " not found";
  Result<Loaded> a = Load({{"delay_column", "none"}});
  Result<Loaded> b = Load({{"time_column", "raw_time"}});
  ASSERT_TRUE(a.ok()) << a.status().message();
  ASSERT_TRUE(b.ok()) << b.status().message();
  ASSERT_EQ(a->obs.size(), 5735);
  EXPECT_EQ(a->obs.num_events(), 1147);
  EXPECT_EQ(a->obs.devices.size(), 27);
  // time and delay are written to 3 decimals: they agree to 0.001 ns.
  double worst = 0;
  for (int64_t i = 0; i < a->obs.size(); ++i) {
    worst = std::max(worst, std::abs(a->obs.value[i].Minus(b->obs.value[i])));
  }
  EXPECT_LE(worst, 0.001 + 1e-9);
}

TEST(OpenSkyMlat, HeldOutSynchronisationAtTheNoiseLevel) {
  if (!std::filesystem::exists(kPath)) GTEST_SKIP() << kPath << " not found";
  Result<Loaded> r = Load({{"delay_column", "none"}, {"skew", false}});
  ASSERT_TRUE(r.ok()) << r.status().message();
  Result<std::vector<EventMethodComparison>> c =
      CompareEventMethods(*r->model, r->obs, {});
  ASSERT_TRUE(c.ok()) << c.status().message();
  ASSERT_EQ(c->size(), 3u);
  const auto& none = (*c)[0];
  const auto& rbs = (*c)[1];
  const auto& joint = (*c)[2];
  ASSERT_TRUE(none.ok && rbs.ok && joint.ok) << rbs.message << joint.message;
  EXPECT_LT(joint.heldout.rmse, none.heldout.rmse);
  EXPECT_LT(rbs.heldout.rmse, none.heldout.rmse);
  EXPECT_LE(joint.heldout.mean_abs_error, rbs.heldout.mean_abs_error);
  EXPECT_LE(joint.heldout.rmse, rbs.heldout.rmse * 1.01);
  // Pairs of readings with 200–350 ns noise each: √2 × that, plus outliers.
  EXPECT_GT(joint.heldout.rmse, 250);
  EXPECT_LT(joint.heldout.rmse, 500);
  // Blocked folds (contiguous runs of broadcasts) tell the same story.
  EventComparisonOptions blocked;
  blocked.blocked = true;
  Result<std::vector<EventMethodComparison>> b =
      CompareEventMethods(*r->model, r->obs, blocked);
  ASSERT_TRUE(b.ok()) << b.status().message();
  EXPECT_LT((*b)[2].heldout.rmse, 500);
  // Two connected groups of receivers: a gauge for each.
  Result<EventFitResult> fit = CalibrateEvents(*r->model, r->obs, {});
  ASSERT_TRUE(fit.ok()) << fit.status().message();
  EXPECT_EQ(fit->calibration.gauge.size(), 2u);
  // GPS-timed: every fitted offset is within a microsecond.
  const ParameterValues& v = fit->calibration.values;
  for (int32_t d = 0; d < r->obs.devices.size(); ++d) {
    if (v.usable(d, ClockModel::kOffset)) {
      EXPECT_LT(std::abs(v.value(d, ClockModel::kOffset)), 1000)
          << r->obs.devices.name(d);
    }
  }
}

TEST(OpenSkyMlat, SubtractingTheDelaysTwiceGetsANote) {
  // `time` already has the delay removed: subtracting the delay column
  // again leaves residuals that follow the delays, and the fit says so.
  if (!std::filesystem::exists(kPath)) GTEST_SKIP() << kPath << " not found";
  const auto noted = [](const CalibrationResult& c) {
    for (const std::string& n : c.notes) {
      if (n.find("may already have the delays removed") != std::string::npos) {
        return true;
      }
    }
    return false;
  };
  Result<Loaded> twice = Load(nlohmann::json::object());
  ASSERT_TRUE(twice.ok()) << twice.status().message();
  Result<EventFitResult> bad = CalibrateEvents(*twice->model, twice->obs, {});
  ASSERT_TRUE(bad.ok()) << bad.status().message();
  EXPECT_TRUE(noted(bad->calibration));
  Result<Loaded> once = Load({{"delay_column", "none"}});
  ASSERT_TRUE(once.ok()) << once.status().message();
  Result<EventFitResult> good = CalibrateEvents(*once->model, once->obs, {});
  ASSERT_TRUE(good.ok()) << good.status().message();
  EXPECT_FALSE(noted(good->calibration));
}

}  // namespace
}  // namespace macrocal::clock
