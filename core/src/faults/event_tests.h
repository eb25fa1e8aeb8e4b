// The test of whole events (internal to core/src/faults), for event models:
// is an event's stimulus itself wrong? (OpenSky: an aircraft whose reported
// position is wrong gives every receiver of its message a wrong propagation
// delay, so all its readings disagree, each by its own amount.)
//
// The alternative is an arbitrary error on every reading of the event. Its
// likelihood-ratio statistic is the event's share of the weighted sum of
// squares, S_e = Σ_{i ∈ e} w_i r_i² / σ² over the event's fitted readings
// (model units r, weights w, noise scale σ of the round). When the device
// parameters are known, the residuals of one event are the readings less
// their weighted mean, and S_e is exactly χ² with n_e − 1 degrees of
// freedom; with the device parameters estimated its mean is exactly the
// event's redundancy Σ_{i ∈ e} (1 − h_ii), which is the dof used (a
// first-moment match; it tends to n_e − 1 as each device sees many events).
// The events tested (three fitted readings or more: an event of two is one
// difference, which the reading test already covers) form one family, at
// the Šidák level over their number, as the readings and devices do.
//
// Event or reading? A single faulty reading also makes its event reject.
// The single-reading hypothesis is nested in the event hypothesis: with
// one bias on the event's worst reading k (largest w_k²), the event's sum
// of squares drops by w_k² (exactly so when the device parameters are
// known), leaving R_e = S_e − w_k² on dof_e − 1 degrees of freedom. An
// event is a *candidate* for exclusion when its test rejects and R_e still
// rejects at the same level: one faulty reading does not explain it.
#ifndef MACROCAL_CORE_SRC_FAULTS_EVENT_TESTS_H_
#define MACROCAL_CORE_SRC_FAULTS_EVENT_TESTS_H_

#include <cstdint>
#include <vector>

#include "faults/fault_statistics.h"
#include "macrocal/faults.h"

namespace macrocal::faults_internal {

struct EventTestResult {
  int32_t event = 0;
  std::vector<int64_t> readings;  // fitted readings of the event
  double statistic = 0;           // S_e
  double dof = 0;                 // Σ (1 − h_ii)
  double p_value = 1;
  int64_t worst = -1;    // its testable reading of largest |w|
  double remainder = 0;  // R_e = max(0, S_e − w_worst²)
  double remainder_dof = 0;
  double remainder_p_value = 1;
  bool rejects = false;    // p_value below the family's level
  bool candidate = false;  // rejects, and R_e too
};

struct EventRoundTests {
  std::vector<EventTestResult> events;  // the events tested
  double level = 0;                     // Šidák level per event
};

// The events of `readings_of_event` with three fitted readings or more, at
// the round's residuals and noise scale.
EventRoundTests TestEvents(
    const std::vector<std::vector<int64_t>>& readings_of_event,
    const RoundResiduals& round, const RoundTests& tests,
    const FaultOptions& options);

// The Šidák-adjusted p-value 1 − (1 − p)^n of the most significant of n
// tests: the family-wise p-value that puts tests of different families on
// one scale.
double SidakAdjusted(double p_value, int64_t tests);

}  // namespace macrocal::faults_internal

#endif  // MACROCAL_CORE_SRC_FAULTS_EVENT_TESTS_H_
