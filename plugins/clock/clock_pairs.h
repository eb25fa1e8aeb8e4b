// The exact reduction of broadcast receptions to receiver pairs.
//
// An event e heard by receivers i = 1..k at local times x_i (inverse-variance
// weights w_i) with unknown global time T_e contributes Σ w_i (g_i(x_i) −
// T_e)² to a least-squares fit. Eliminating T_e (its optimum is the weighted
// mean) leaves Σ_{i<j} (w_i w_j / W)(g_i(x_i) − g_j(x_j))² with W = Σ w_i:
// least squares over all k(k−1)/2 pairs, pair weight w_i w_j / W (1/k for
// unit weights), gives exactly the same clock parameters. A pair row stores
// source = i, target = j, value = τ_j, reference = τ_i (local times centred
// per clock, ClockModel).
#ifndef MACROCAL_PLUGINS_CLOCK_CLOCK_PAIRS_H_
#define MACROCAL_PLUGINS_CLOCK_CLOCK_PAIRS_H_

#include <cstdint>
#include <vector>

#include "clock/receptions.h"
#include "macrocal/observations.h"

namespace macrocal::clock {

struct ClockPairs {
  PairObservations pairs;      // devices = the receptions' receivers
  std::vector<int32_t> event;  // event of every pair row
};

// Pairs of the events with event_mask[e] != 0 (empty mask: every event);
// input_row of a pair is the input row of its second reception.
ClockPairs ReceptionsToPairs(const Receptions& receptions,
                             const std::vector<int64_t>& centres,
                             const std::vector<uint8_t>& event_mask = {});

}  // namespace macrocal::clock

#endif  // MACROCAL_PLUGINS_CLOCK_CLOCK_PAIRS_H_
