// Real data, known answer: Decawave DW1000 two-way ranging on a regular
// pentagon (../shared/data/uwb-dw1000-pentagon, A. Kasdorf 2018). With one
// tied bias per device and unit gain, the TOF model's joint fit must give the
// author's published antenna delays to 0.01 DW1000 time unit.
#include <gtest/gtest.h>

#include <filesystem>
#include <map>

#include "macrocal/calibration.h"
#include "macrocal/csv_table.h"
#include "macrocal/pair_observation_io.h"
#include "ranging/tof_model.h"

namespace macrocal::ranging {
namespace {

// 1 DW1000 time unit = 1/(128 · 499.2 MHz) of round trip; as a one-way
// distance: c / (128 · 499.2e6) metres.
constexpr double kMetresPerUnit = 299792458.0 / (128.0 * 499.2e6);

TEST(UwbPentagon, JointTiedBiasReproducesThePublishedAntennaDelays) {
  const std::string path =
      std::string(MACROCAL_SHARED_DATA) + "/uwb-dw1000-pentagon/ranges.csv";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " not found";
  Result<CsvTable> table = CsvTable::ReadFile(path);
  ASSERT_TRUE(table.ok()) << table.status().message();
  TofModel model({"m", /*tie_tx_rx=*/true, /*fixed_gain=*/true});
  Result<PairObservations> obs =
      ReadPairObservations(*table, model.columns(), {true, false});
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

}  // namespace
}  // namespace macrocal::ranging
