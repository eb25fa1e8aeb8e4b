#include "faults/event_tests.h"

#include <algorithm>
#include <cmath>

namespace macrocal::faults_internal {

EventRoundTests TestEvents(
    const std::vector<std::vector<int64_t>>& readings_of_event,
    const RoundResiduals& round, const RoundTests& tests,
    const FaultOptions& options) {
  EventRoundTests out;
  const double sigma2 = tests.global.sigma * tests.global.sigma;
  for (size_t e = 0; e < readings_of_event.size(); ++e) {
    EventTestResult t;
    t.event = static_cast<int32_t>(e);
    for (int64_t i : readings_of_event[e]) {
      if (!std::isfinite(round.residual[i])) continue;  // excluded, unused
      t.readings.push_back(i);
      t.statistic += round.weight[i] * round.residual[i] * round.residual[i];
      t.dof += std::max(0.0, 1 - round.leverage[i]);
      if (tests.testable[i] &&
          (t.worst < 0 || std::abs(tests.w[i]) > std::abs(tests.w[t.worst]))) {
        t.worst = i;
      }
    }
    if (t.readings.size() < 3 || t.worst < 0 || !(t.dof > 1)) continue;
    t.statistic /= sigma2;
    t.p_value = ChiSquaredUpperTail(t.statistic, t.dof);
    t.remainder =
        std::max(0.0, t.statistic - tests.w[t.worst] * tests.w[t.worst]);
    t.remainder_dof = t.dof - 1;
    t.remainder_p_value = ChiSquaredUpperTail(t.remainder, t.remainder_dof);
    out.events.push_back(std::move(t));
  }
  out.level =
      SidakLevel(options.alpha, static_cast<int64_t>(out.events.size()));
  for (EventTestResult& t : out.events) {
    t.rejects = t.p_value < out.level;
    t.candidate = t.rejects && t.remainder_p_value < out.level;
  }
  return out;
}

double SidakAdjusted(double p_value, int64_t tests) {
  if (!(p_value > 0)) return 0;
  if (p_value >= 1 || tests <= 1) return std::min(1.0, p_value);
  return -std::expm1(static_cast<double>(tests) * std::log1p(-p_value));
}

}  // namespace macrocal::faults_internal
