// PairObservations: the observation store, one row per observation, columnar.
//
// An observation relates two devices playing two roles (the model names them:
// transmitter and receiver for ranging). `value` is the raw reading,
// `reference` the known answer when the data has one (the true distance for
// ranging; NaN otherwise) and `weight` its relative weight (1 by default). Many
// rows for the same pair are repeated measurements and are all kept.
#ifndef MACROCAL_OBSERVATIONS_H_
#define MACROCAL_OBSERVATIONS_H_

#include <cstdint>
#include <vector>

#include "macrocal/device_registry.h"

namespace macrocal {

// Readings and known answers must lie within ±kMaxObservationMagnitude:
// the solver squares them (and their products with weights and gains), and
// 1e150² = 1e300 still leaves room below the largest double (1.8e308).
// Readers refuse what lies beyond, with its position.
constexpr double kMaxObservationMagnitude = 1e150;

struct PairObservations {
  DeviceRegistry devices;
  std::vector<int32_t> source;     // device index, role 0 (e.g. transmitter)
  std::vector<int32_t> target;     // device index, role 1 (e.g. receiver)
  std::vector<double> value;       // raw reading
  std::vector<double> reference;   // known answer, or empty when absent
  std::vector<double> weight;      // empty when every weight is 1
  std::vector<int64_t> input_row;  // row of the input table, for messages

  int64_t size() const { return static_cast<int64_t>(source.size()); }
  bool has_reference() const { return !reference.empty(); }
  double weight_of(int64_t i) const { return weight.empty() ? 1.0 : weight[i]; }
  // Rows selected by `mask` (mask[i] != 0), devices unchanged.
  PairObservations Subset(const std::vector<uint8_t>& mask) const;
};

}  // namespace macrocal

#endif  // MACROCAL_OBSERVATIONS_H_
