// Fault injection for simulated networks: one model-free step after any
// simulator, so that every layout can inject the same kinds of fault and a
// benchmark knows the answer.
//
// A simulator says where its readings are (FaultTargets): the CSV column of
// the reading a fault changes, the columns naming the device in each role
// (transmitter, receiver; clock; sensor), the column that orders readings
// in time (if any), and each row's noise standard deviation in the
// reading's unit. Sizes are in units of that noise: a fault of size 5 moves
// a reading by 5 σ of its own noise. `count` devices are chosen at random
// among those that play `role`, and their readings in that role change:
//
//   bias    v + size·σ
//   gain    m + (v − m)(1 + g), m the device's median reading, g such that
//           the change at one standard deviation of its readings is size·σ̄
//   noise   v + σ·√(size² − 1)·N(0, 1): the device's noise is size × σ
//   stuck   every reading equals the device's first (size not used)
//   step    v + size·σ for t ≥ t_c, t_c a random time in the middle half
//           of the device's span (between its readings' 25th and 75th
//           percentiles in time)
//   drift   v + size·σ·(t − t_c)/(t_end − t_c) for t > t_c: from t_c on the
//           device drifts away, reaching size·σ at its last reading (a
//           change of rate, which a constant skew does not absorb)
//   nlos    each reading with probability `fraction`: v + size·σ·(1 + U),
//           U ~ U(0, 1), always positive (a blocked line of sight: a longer
//           range, a later arrival, a hotter reading)
//
// The CSV gains a column `fault` (1 on every reading changed, else 0), and
// the truth JSON a key `injected_faults` (kind, size, role, devices, lines).
// Seeded: the same options give the same bytes.
#ifndef MACROCAL_FAULT_INJECTION_H_
#define MACROCAL_FAULT_INJECTION_H_

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "macrocal/registry.h"
#include "macrocal/status.h"

namespace macrocal {

struct FaultInjection {
  std::string kind;  // empty or "none": nothing injected
  double size = 5;   // in σ of the readings' noise
  int64_t count = 1;
  std::string role;       // empty: the layout's first role
  double fraction = 0.4;  // nlos: share of the device's readings
  uint64_t seed = 1;
};

// The kinds, in the order of the header comment.
const std::vector<std::string>& FaultKinds();

// The options of fault injection, for every layout (flags --fault,
// --fault-size, ...): fault, fault_size, fault_count, fault_role,
// fault_fraction, fault_seed (absent: the layout's seed).
const std::vector<OptionSpec>& FaultInjectionOptions();

// From options checked against FaultInjectionOptions(); `layout_options`
// supplies the seed when fault_seed is absent.
Result<FaultInjection> FaultInjectionFromJson(
    const nlohmann::json& options, const nlohmann::json& layout_options);

// Changes `simulated` (its CSV, truth and targets) as the header comment
// says. Errors: an unknown kind or role, a count larger than the devices
// of the role, step or drift without an order column, sizes in σ of a
// simulation without noise.
Status InjectFaults(const FaultInjection& injection, Simulated* simulated);

}  // namespace macrocal

#endif  // MACROCAL_FAULT_INJECTION_H_
