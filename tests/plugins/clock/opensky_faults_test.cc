// Real data: event-level fault exclusion on the OpenSky receptions
// (../shared/data/clock-opensky-mlat; docs/faults.md, "Events excluded
// whole"). Aircraft whose reported position is wrong give every receiver a
// wrong subtracted delay: such events must go whole, and fitting without
// them must not make the held-out synchronisation error worse. Held out by
// the file's `set` column (four contiguous stretches of time): each set is
// calibrated from the other three, with all their events and without the
// events fault detection excludes, and judged on the same held-out events.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <set>
#include <string>
#include <vector>

#include "builtin/builtin_plugins.h"
#include "clock/clock_model.h"
#include "macrocal/csv_table.h"
#include "macrocal/event_fit.h"
#include "macrocal/event_observation_io.h"
#include "macrocal/faults.h"

namespace macrocal::clock {
namespace {

const std::string kPath =
    std::string(MACROCAL_SHARED_DATA) + "/clock-opensky-mlat/receptions.csv";
const nlohmann::json kOptions = {{"delay_column", "none"}, {"skew", false}};

struct Errors {
  double sum2 = 0, sum_abs = 0;
  int64_t pairs = 0;
  double rmse() const { return std::sqrt(sum2 / static_cast<double>(pairs)); }
  double mean() const { return sum_abs / static_cast<double>(pairs); }
};

TEST(OpenSkyFaults, WrongAircraftEventsGoWholeAndTheHeldOutErrorDoesNotGrow) {
  if (!std::filesystem::exists(kPath)) GTEST_SKIP() << kPath << " not found";
  // Fault detection on the whole file, as `macrocal faults --model clock
  // --option delay_column=none --option skew=false`.
  FitRequest request;
  request.model = "clock";
  request.model_options = kOptions;
  request.input = kPath;
  Result<FaultReport> report = DetectFaults(BuiltinRegistry(), request, {});
  ASSERT_TRUE(report.ok()) << report.status().message();
  // Measured: 38 events excluded whole in the 50 rounds, each with all
  // five readings, still rejecting without its worst reading.
  EXPECT_GE(report->flagged_events.size(), 20u) << FaultReportText(*report);
  std::set<std::string> bad;
  for (const EventTest& e : report->flagged_events) {
    EXPECT_EQ(e.lines.size(), 5u) << e.event;
    EXPECT_LT(e.remainder_p_value, 1e-6) << e.event;
    bad.insert(e.event);
  }
  // The calibrations by set.
  Result<CsvTable> table = CsvTable::ReadFile(kPath);
  ASSERT_TRUE(table.ok()) << table.status().message();
  Result<std::unique_ptr<EventModel>> bare = ClockModel::Create(kOptions);
  ASSERT_TRUE(bare.ok()) << bare.status().message();
  Result<EventObservations> obs =
      ReadEventObservations(*table, (*bare)->columns());
  ASSERT_TRUE(obs.ok()) << obs.status().message();
  Result<nlohmann::json> filled = (*bare)->OptionsFromData(*obs);
  ASSERT_TRUE(filled.ok()) << filled.status().message();
  Result<std::unique_ptr<EventModel>> model = ClockModel::Create(*filled);
  ASSERT_TRUE(model.ok()) << model.status().message();
  const int set_column = table->ColumnIndex("set");
  ASSERT_GE(set_column, 0);
  std::vector<std::string> set_of(obs->num_events());
  std::vector<uint8_t> flagged(obs->num_events(), 0);
  for (int64_t i = 0; i < obs->size(); ++i) {
    set_of[obs->event[i]] = table->Field(obs->input_row[i], set_column);
  }
  for (int32_t e = 0; e < obs->num_events(); ++e) {
    flagged[e] = bad.count(obs->event_ids[e]) > 0;
  }
  const std::vector<std::vector<int64_t>> by_event = obs->ByEvent();
  Errors all, without;
  for (const std::string s : {"1", "2", "3", "4"}) {
    std::vector<uint8_t> train(obs->num_events()), kept(obs->num_events());
    for (int32_t e = 0; e < obs->num_events(); ++e) {
      train[e] = set_of[e] != s;
      kept[e] = train[e] && !flagged[e];
    }
    for (Errors* errors : {&all, &without}) {
      const EventObservations subset =
          obs->SubsetOfEvents(errors == &all ? train : kept);
      Result<EventFitResult> fit = CalibrateEvents(**model, subset, {});
      ASSERT_TRUE(fit.ok()) << fit.status().message();
      const std::vector<std::optional<ExactNumber>> t =
          CalibrateReadings(**model, *obs, fit->calibration.values);
      // The held-out events fault detection keeps, for both fits.
      for (int32_t e = 0; e < obs->num_events(); ++e) {
        if (set_of[e] != s || flagged[e]) continue;
        const std::vector<int64_t>& r = by_event[e];
        for (size_t a = 0; a < r.size(); ++a) {
          for (size_t b = a + 1; b < r.size(); ++b) {
            if (!t[r[a]] || !t[r[b]]) continue;
            const double d = t[r[a]]->Minus(*t[r[b]]);
            errors->sum2 += d * d;
            errors->sum_abs += std::abs(d);
            ++errors->pairs;
          }
        }
      }
    }
  }
  ASSERT_EQ(all.pairs, without.pairs);
  ASSERT_GT(all.pairs, 10000);
  // Measured: RMS 303.1 -> 302.0 ns, mean |e| 172.7 -> 170.8 ns.
  EXPECT_LE(without.rmse(), all.rmse()) << all.rmse() << " " << without.rmse();
  EXPECT_LE(without.mean(), all.mean()) << all.mean() << " " << without.mean();
  RecordProperty("rmse_all", std::to_string(all.rmse()));
  RecordProperty("rmse_without", std::to_string(without.rmse()));
  RecordProperty("mean_all", std::to_string(all.mean()));
  RecordProperty("mean_without", std::to_string(without.mean()));
}

}  // namespace
}  // namespace macrocal::clock
