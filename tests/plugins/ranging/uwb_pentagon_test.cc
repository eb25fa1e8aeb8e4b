// Real data, known answer: Decawave DW1000 two-way ranging on a regular
// pentagon (../shared/data/uwb-dw1000-pentagon, A. Kasdorf 2018). With one
// tied bias per device and unit gain, the TOF model's joint fit must give the
// author's published antenna delays to 0.01 DW1000 time unit.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <map>

#include "macrocal/calibration.h"
#include "macrocal/csv_table.h"
#include "macrocal/localisation.h"
#include "macrocal/pair_observation_io.h"
#include "macrocal/repeated_observations.h"
#include "ranging/tof_model.h"

namespace macrocal::ranging {
namespace {

// 1 DW1000 time unit = 1/(128 · 499.2 MHz) of round trip; as a one-way
// distance: c / (128 · 499.2e6) metres.
constexpr double kMetresPerUnit = 299792458.0 / (128.0 * 499.2e6);

const std::string kPath =
    std::string(MACROCAL_SHARED_DATA) + "/uwb-dw1000-pentagon/ranges.csv";

// The ranges, read for `model` (the caller skips when the file is absent).
Result<PairObservations> ReadRanges(const TofModel& model) {
  Result<CsvTable> table = CsvTable::ReadFile(kPath);
  if (!table.ok()) return table.status();
  return ReadPairObservations(*table, model.columns(), {true, false});
}

TEST(UwbPentagon, JointTiedBiasReproducesThePublishedAntennaDelays) {
  if (!std::filesystem::exists(kPath)) GTEST_SKIP() << kPath << " not found";
  TofModel model({"m", /*tie_tx_rx=*/true, /*fixed_gain=*/true});
  Result<PairObservations> obs = ReadRanges(model);
  ASSERT_TRUE(obs.ok()) << obs.status().message();
  ASSERT_EQ(obs->size(), 20000);
  Result<CalibrationResult> fit = Calibrate(model, *obs, {});
  ASSERT_TRUE(fit.ok()) << fit.status().message();
  ASSERT_EQ(fit->gauge.size(), 1u);
  EXPECT_TRUE(fit->gauge[0].directions.empty()) << "odd cycles leave no gauge";
  EXPECT_EQ(fit->gauge[0].rank, fit->gauge[0].unknowns);
  const std::map<std::string, double> published = {{"176", 16441.963665},
                                                   {"177", 16401.094099},
                                                   {"178", 16401.768427},
                                                   {"179", 16384.312134},
                                                   {"180", 16435.109340}};
  for (const auto& [id, units] : published) {
    const int32_t d = obs->devices.Find(id);
    ASSERT_GE(d, 0) << id;
    // d* = d + δ_t + δ_r: the bias is minus the antenna delay.
    const double delay_units =
        -fit->values.value(d, TofModel::kTxBias) / kMetresPerUnit;
    EXPECT_NEAR(delay_units, units, 0.01) << "device " << id;
    EXPECT_EQ(fit->values.status(d, TofModel::kTxBias),
              ParameterStatus::kEstimated);
  }
}

// Issue 12: with the positions of 3 of the 5 nodes known (a regular
// pentagon of side 4.5 m, nodes 176–180 in ring order) and no truth,
// joint localisation gives the antenna delays of the fit with all the
// truth to 0.25 m and places the other two nodes to 0.35 m (measured:
// 0.18 m and 0.27 m), on the per-pair medians (the ranges have outliers).
TEST(UwbPentagon, ThreeAnchorsPlaceTheOtherTwoAndKeepTheDelays) {
  if (!std::filesystem::exists(kPath)) GTEST_SKIP() << kPath << " not found";
  TofModel model({"m", /*tie_tx_rx=*/true, /*fixed_gain=*/true});
  Result<PairObservations> raw = ReadRanges(model);
  ASSERT_TRUE(raw.ok()) << raw.status().message();
  const PairObservations obs =
      AggregateRepeatedObservations(*raw, Aggregation::kMedian).observations;
  Result<CalibrationResult> truth = Calibrate(model, obs, {});
  ASSERT_TRUE(truth.ok()) << truth.status().message();
  const double pi = std::acos(-1.0);
  const double radius = 4.5 / (2 * std::sin(pi / 5));
  std::map<std::string, std::pair<double, double>> where;
  for (int k = 0; k < 5; ++k) {
    const double a = pi / 2 + 2 * pi * k / 5;
    where[std::to_string(176 + k)] = {radius * std::cos(a),
                                      radius * std::sin(a)};
  }
  KnownPositions anchors;
  anchors.name = "anchors.csv";
  for (const char* id : {"176", "177", "178"}) {
    anchors.device.push_back(id);
    anchors.coordinates.push_back(where[id].first);
    anchors.coordinates.push_back(where[id].second);
    anchors.line.push_back(static_cast<int64_t>(anchors.device.size()) + 1);
  }
  Result<LocalisationResult> located =
      CalibrateWithPositions(model, obs, anchors, {});
  ASSERT_TRUE(located.ok()) << located.status().message();
  for (const auto& [id, xy] : where) {
    const int32_t d = obs.devices.Find(id);
    EXPECT_NEAR(located->calibration.values.value(d, TofModel::kTxBias),
                truth->values.value(d, TofModel::kTxBias), 0.25)
        << "device " << id;
    const double dx = located->positions.position[2 * d] - xy.first;
    const double dy = located->positions.position[2 * d + 1] - xy.second;
    EXPECT_LT(std::hypot(dx, dy), 0.35) << "device " << id;
    if (id == "179" || id == "180") {
      EXPECT_EQ(located->positions.status[d], PositionStatus::kEstimated);
      EXPECT_GT(located->positions.sigma[2 * d], 0.0);
    }
  }
}

}  // namespace
}  // namespace macrocal::ranging
