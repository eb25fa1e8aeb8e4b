// Fitting clocks: the two strategies.
//
//   none       every clock as it is (offset 0, skew 0): the baseline
//   joint      all clocks at once (Karp et al.: the globally consistent,
//              minimum-variance answer): the core's joint method on the
//              pair rows, one CHOLMOD solve per component.
//   reference  classic RBS (Elson et al.): per connected component a
//              reference clock; every other clock is fitted against one
//              neighbour already synchronised, on the events the two share
//              only (pairwise offset = weighted mean difference, skew = the
//              slope of the pairwise regression), chained outwards from the
//              reference in breadth-first order (fewest hops, then most
//              shared events). Errors accumulate along the chain.
//
// Gauge: `reference` keeps the reference clock at offset 0, skew 0 (global
// time is its clock); `sum-to-zero` (the default, "mean of the clocks")
// maps the result to Σ skew = 0 and zero mean correction. Both are reported
// per component.
#ifndef MACROCAL_PLUGINS_CLOCK_CLOCK_FIT_H_
#define MACROCAL_PLUGINS_CLOCK_CLOCK_FIT_H_

#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "clock/clock_model.h"
#include "clock/clock_pairs.h"
#include "macrocal/calibration.h"

namespace macrocal::clock {

enum class Strategy { kNone, kReference, kJoint };
const char* ToString(Strategy s);
Result<Strategy> ParseStrategy(std::string_view name);

struct ClockFitOptions {
  Strategy strategy = Strategy::kJoint;
  GaugePolicy gauge = GaugePolicy::kSumToZero;
  std::string reference;       // reference clock id (empty: most receptions)
  Loss loss = Loss::kSquared;  // joint only
};

struct ClockFit {
  Strategy strategy = Strategy::kJoint;
  GaugePolicy gauge = GaugePolicy::kSumToZero;
  ParameterValues values;
  std::vector<ComponentGauge> components;
  std::vector<std::string> notes;
  int64_t pair_rows = 0;
  int64_t unknowns = 0;
  double rms_residual = 0;  // weighted RMS of global_b − global_a over pairs
  std::string backend;
  // Standard errors (joint, reference gauge): clock × {offset, skew}, NaN
  // where none; `sigma_note` says how they were scaled or why there are none.
  std::vector<double> sigma;
  std::string sigma_note;
  double Sigma(int32_t clock, int slot) const {
    return sigma.empty() ? std::numeric_limits<double>::quiet_NaN()
                         : sigma[static_cast<size_t>(clock) * 2 + slot];
  }
};

Result<ClockFit> FitClocks(const ClockModel& model, const ClockPairs& pairs,
                           const ClockFitOptions& options);

}  // namespace macrocal::clock

#endif  // MACROCAL_PLUGINS_CLOCK_CLOCK_FIT_H_
