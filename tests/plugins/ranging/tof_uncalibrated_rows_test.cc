#include "macrocal/uncalibrated_rows.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <limits>
#include <vector>

#include "ranging/tof_model.h"
#include "testing/pair_rows.h"

namespace macrocal {
namespace {

using ::testing::ElementsAre;
using Slot = ranging::TofModel::Slot;

class UncalibratedRowsTest : public ::testing::Test {
 protected:
  UncalibratedRowsTest()
      : model_(ranging::TofOptions{}),
        obs_(testing::Rows({{"a", "b", 2, 1},
                            {"a", "x", 2, 1},
                            {"b", "c", 2, 1},
                            {"c", "a", 2, 1},
                            {"b", "a", 2, 1},
                            {"x", "c", 2, 1}})),
        values_(obs_.devices.size(), {0, 0, 0.5, 0.5}) {
    for (int32_t d = 0; d < values_.num_devices(); ++d) {
      for (int s = 0; s < values_.num_slots(); ++s) {
        values_.set_status(d, s, ParameterStatus::kEstimated);
      }
    }
    known_.assign(static_cast<size_t>(obs_.devices.size()), true);
  }
  int32_t Device(const char* id) const { return obs_.devices.Find(id); }
  UncalibratedRows Explain() const {
    return ExplainUncalibrated(model_, obs_, values_, known_,
                               model_.Calibrate(obs_, values_));
  }

  ranging::TofModel model_;
  PairObservations obs_;
  ParameterValues values_;
  std::vector<bool> known_;
};

TEST_F(UncalibratedRowsTest, EveryRowCalibrated) {
  const UncalibratedRows why = Explain();
  EXPECT_EQ(why.total(), 0);
  EXPECT_TRUE(why.unidentified_parameters.empty());
}

TEST_F(UncalibratedRowsTest, EachCauseCountedSeparately) {
  // x is not in the parameter file: rows 1 (a → x) and 5 (x → c).
  known_[static_cast<size_t>(Device("x"))] = false;
  for (int s = 0; s < values_.num_slots(); ++s) {
    values_.set_status(Device("x"), s, ParameterStatus::kUnidentified);
  }
  // c's receiver gain is unidentified: row 2 (b → c) needs it; row 3
  // (c → a) uses c as transmitter only.
  values_.set_status(Device("c"), Slot::kRxGain,
                     ParameterStatus::kUnidentified);
  // b's transmitter gain overflows the calibrated value: row 4 (b → a).
  values_.value(Device("b"), Slot::kTxGain) =
      std::numeric_limits<double>::max();
  const UncalibratedRows why = Explain();
  EXPECT_THAT(why.device_unknown, ElementsAre(1, 5));
  EXPECT_THAT(why.parameter_unidentified, ElementsAre(2));
  EXPECT_THAT(why.not_finite, ElementsAre(4));
  EXPECT_THAT(why.unidentified_parameters, ElementsAre("c:rx_gain"));
  EXPECT_EQ(why.total(), 4);
}

TEST_F(UncalibratedRowsTest, AnUnknownDeviceComesFirst) {
  // A row whose device is unknown is not also counted as unidentified.
  known_[static_cast<size_t>(Device("x"))] = false;
  for (int s = 0; s < values_.num_slots(); ++s) {
    values_.set_status(Device("x"), s, ParameterStatus::kUnidentified);
  }
  const UncalibratedRows why = Explain();
  EXPECT_THAT(why.device_unknown, ElementsAre(1, 5));
  EXPECT_TRUE(why.parameter_unidentified.empty());
  EXPECT_TRUE(why.unidentified_parameters.empty());
}

TEST_F(UncalibratedRowsTest, UnidentifiedParametersNamedOnce) {
  values_.set_status(Device("a"), Slot::kTxBias,
                     ParameterStatus::kUnidentified);
  values_.set_status(Device("a"), Slot::kRxBias,
                     ParameterStatus::kUnidentified);
  const UncalibratedRows why = Explain();
  // a transmits in rows 0 and 1, receives in rows 3 and 4.
  EXPECT_THAT(why.parameter_unidentified, ElementsAre(0, 1, 3, 4));
  EXPECT_THAT(why.unidentified_parameters,
              ElementsAre("a:tx_bias", "a:rx_bias"));
  EXPECT_TRUE(why.not_finite.empty());
}

}  // namespace
}  // namespace macrocal
