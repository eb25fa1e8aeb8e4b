// The observed pairs of a localisation with one distance each, and
// Levenberg–Marquardt (Ceres) fitting positions to them.
#ifndef MACROCAL_LOCALISATION_PAIR_DISTANCES_H_
#define MACROCAL_LOCALISATION_PAIR_DISTANCES_H_

#include <cstdint>
#include <vector>

#include "macrocal/model.h"

namespace macrocal::localisation_internal {

// One observed pair (a < b) and its mean distance.
struct PairDistance {
  int32_t a, b;
  double distance;
};

// The pairs of `observations` with the weighted mean of the distances
// `distance` (one per row; rows whose distance is not a finite positive
// number are left out).
std::vector<PairDistance> PairMeanDistances(
    const PairObservations& observations, const std::vector<double>& distance);

// Levenberg–Marquardt (Ceres) on the positions alone, Σ (‖p_a − p_b‖ −
// r_ab)² over `pairs`, from `position` (device × dimension; NaN: not
// placed, left out), the devices with a finite `known` fixed. With
// `affine` (in: a start, e.g. {1, 0}; out: the estimate) every range r is
// first mapped to affine[0]·r + affine[1], one uniform calibration of the
// ranges fitted with the positions. Returns the final sum.
double RefinePositions(const std::vector<PairDistance>& pairs, int dimension,
                       const std::vector<double>& known,
                       std::vector<double>* position, double* affine = nullptr);

}  // namespace macrocal::localisation_internal

#endif  // MACROCAL_LOCALISATION_PAIR_DISTANCES_H_
