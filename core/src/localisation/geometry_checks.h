// What the anchors and the observed pairs can fix of the positions, before
// the joint fit (which then finds what the calibration parameters add).
//
// Anchors: in every connected component the anchors must span the space
// (D + 1 of them not on one line in 2-D, not on one plane in 3-D);
// otherwise translating, rotating or reflecting the other positions
// changes no distance, and CheckAnchors refuses, saying which.
//
// Rigidity: the rank of the rigidity matrix (one row per observed pair,
// ∂‖p_a − p_b‖/∂p over the coordinates of the devices to place) at generic
// positions (random, seeded) tells whether the pairs fix every position
// locally given the anchors; its null space names the devices that can
// move. A device with exactly D placed neighbours is locally fixed but may
// be reflected (flip ambiguity): counted apart.
#ifndef MACROCAL_LOCALISATION_GEOMETRY_CHECKS_H_
#define MACROCAL_LOCALISATION_GEOMETRY_CHECKS_H_

#include <cstdint>
#include <string>
#include <vector>

#include "localisation/start_positions.h"
#include "macrocal/device_registry.h"
#include "macrocal/observations.h"
#include "macrocal/status.h"

namespace macrocal::localisation_internal {

// `known`: device × dimension, NaN where unknown.
Status CheckAnchors(const std::vector<std::vector<int32_t>>& components,
                    const DeviceRegistry& devices, int dimension,
                    const std::vector<double>& known);

// Above this many devices to place the rigidity is not computed (a dense
// eigen decomposition); the joint fit's own rank check still applies.
constexpr int32_t kMaxRigidityDevices = 600;

std::vector<std::string> RigidityNotes(const std::vector<PairDistance>& pairs,
                                       const DeviceRegistry& devices,
                                       int dimension,
                                       const std::vector<double>& known);

// A device to place whose distinct directed pairs (rows with one reading
// each, after averaging) are no more than its unknowns (`unknowns`: its
// coordinates and calibration parameters) is exactly determined at best:
// nothing in the data checks its position, which noise can move far (the
// fit is nonlinear), whatever its σ says. A note names such devices.
std::vector<std::string> RedundancyNotes(const PairObservations& observations,
                                         int dimension,
                                         const std::vector<double>& known,
                                         int unknowns);

}  // namespace macrocal::localisation_internal

#endif  // MACROCAL_LOCALISATION_GEOMETRY_CHECKS_H_
