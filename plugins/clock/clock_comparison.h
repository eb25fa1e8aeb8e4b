// Comparing the strategies on held-out broadcasts.
//
// The events are shuffled with a seeded generator (std::mt19937_64) and
// split: a fraction (default ½) is fitted, the rest held out. For every
// held-out event and every pair of its receivers whose clocks the fit
// calibrated, the synchronisation error is global_b − global_a (the two
// clocks' global times of one event; 0 for perfect clocks): reported as the
// mean of |error|, RMS, 95th percentile of |error| and maximum, in the unit
// of the times. The same on the fitted events ("train").
//
// With truth (the true global time of each event), the error of each clock
// is global_i − truth after one affine map of the estimated global time to
// the true one (the gauge: global time is only defined up to offset and
// rate), fitted over all held-out receptions: RMS per clock.
#ifndef MACROCAL_PLUGINS_CLOCK_CLOCK_COMPARISON_H_
#define MACROCAL_PLUGINS_CLOCK_CLOCK_COMPARISON_H_

#include <cstdint>
#include <string>
#include <vector>

#include "clock/clock_fit.h"
#include "clock/receptions.h"

namespace macrocal::clock {

struct SyncErrorSummary {
  double mean_abs = 0, rms = 0, p95 = 0, max_abs = 0;
  int64_t evaluated = 0;  // pairs with both clocks calibrated
  int64_t total = 0;
};

struct StrategyComparison {
  Strategy strategy = Strategy::kJoint;
  bool ok = true;
  std::string message;  // why the fit failed
  SyncErrorSummary train, heldout;
  // Per clock (receptions' receiver order), held-out, when truth is given:
  // RMS of the gauge-aligned error; NaN for a clock not calibrated or not
  // heard in the held-out events.
  std::vector<double> clock_rms;
  std::vector<double> clock_mean;  // signed mean of the same errors
  std::vector<int64_t> clock_count;
  double truth_rms = 0;  // over all held-out receptions
  // RMS over the clocks of their mean error (the calibration error, with
  // the jitter averaged down by the clock's number of receptions).
  double bias_rms = 0;
  ClockFit fit;  // the fit on the training events
};

struct ClockComparisonOptions {
  std::vector<Strategy> strategies = {Strategy::kNone, Strategy::kReference,
                                      Strategy::kJoint};
  ClockFitOptions fit;  // strategy ignored
  double train_fraction = 0.5;
  uint64_t seed = 1;
};

struct ClockComparison {
  int32_t train_events = 0, heldout_events = 0;
  std::vector<StrategyComparison> strategies;
};

Result<ClockComparison> CompareClockStrategies(
    const ClockModel& model, const Receptions& receptions,
    const ClockComparisonOptions& options);

// Summary of signed errors (NaN entries skipped).
SyncErrorSummary Summarize(const std::vector<double>& errors);

}  // namespace macrocal::clock

#endif  // MACROCAL_PLUGINS_CLOCK_CLOCK_COMPARISON_H_
