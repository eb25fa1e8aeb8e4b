// Starting positions for joint localisation: the devices placed from the
// anchors and the uncalibrated distances, before the joint fit refines
// positions and calibration together.
//
// Two starts, each refined by Levenberg–Marquardt (Ceres) on the positions
// with the anchors fixed, Σ (‖p_a − p_b‖ − (s·r_ab + c))² over the observed
// pairs, r_ab the pair's mean distance under the start's calibration (both
// directions) and s, c one affine map of all ranges fitted with them (the
// anchors fix the scale); the one with the smaller sum is kept:
//   multilateration  anchors first; then, repeatedly, the device with the
//                    most placed neighbours (at least D + 1) by linear
//                    least squares on the differences of its range
//                    equations; devices never reaching D + 1 placed
//                    neighbours start next to their placed neighbours;
//   MDS              classical multidimensional scaling of each connected
//                    component (up to kMaxMdsDevices devices) on shortest
//                    path distances through the observed pairs, mapped onto
//                    the anchors by the similarity (with reflection) that
//                    fits them best.
#ifndef MACROCAL_LOCALISATION_START_POSITIONS_H_
#define MACROCAL_LOCALISATION_START_POSITIONS_H_

#include <cstdint>
#include <string>
#include <vector>

#include "localisation/pair_distances.h"
#include "macrocal/model.h"
#include "macrocal/status.h"

namespace macrocal::localisation_internal {

constexpr int32_t kMaxMdsDevices = 1000;

struct StartPositions {
  std::vector<double> position;  // device × dimension; NaN: not placed
  std::string method;            // "multilateration" or "MDS"
  double cost = 0;  // Σ (‖p_a − p_b‖ − r_ab)² after refinement
  std::vector<std::string> notes;
};

// `known`: device × dimension, NaN for the devices to place; `components`:
// the devices of each connected component of the observations.
Result<StartPositions> FindStartPositions(
    const std::vector<PairDistance>& pairs,
    const std::vector<std::vector<int32_t>>& components, int dimension,
    const std::vector<double>& known);

}  // namespace macrocal::localisation_internal

#endif  // MACROCAL_LOCALISATION_START_POSITIONS_H_
