// Joint localisation and calibration (`fit --positions FILE`): for a pair
// model whose known answer is the distance between the two devices of a
// row (Model::reference_is_distance), the positions of the devices that
// the positions file does not list become unknowns, and the truth of every
// row is replaced by the distance between the (known or estimated)
// positions of its devices. Positions and calibration parameters are then
// fitted together by the joint method (nonlinear least squares, the core's
// Gauss–Newton; docs/auto-calibration.md).
//
// Gauge. Translating, rotating or reflecting all positions changes no
// distance: the anchors (the listed devices, held at their positions) fix
// it, and every connected component needs D + 1 of them that span the
// space (3 not on one line in 2-D, 4 not on one plane in 3-D); with fewer
// the fit is refused with kUnidentifiable, saying what the anchors leave
// free. The model's own declared gauge is fixed as in every joint fit.
//
// Identifiability. Notes say whether the observed pairs fix every position
// given the anchors (generic rigidity) and which devices have a mirror
// position; what the positions and the calibration together cannot
// determine comes out unidentified, as in every fit.
//
// Start. Multilateration from the anchors and classical MDS, each refined
// on the uncalibrated distances by Levenberg–Marquardt (Ceres); the better
// one starts the joint fit (start_positions.h).
//
// Units: positions are in the distance unit of the model's truth (its
// calibrated unit).
#ifndef MACROCAL_LOCALISATION_H_
#define MACROCAL_LOCALISATION_H_

#include "macrocal/calibration.h"
#include "macrocal/positions.h"

namespace macrocal {

struct LocalisationResult {
  // The model's own parameters (the positions are not among them), their
  // uncertainty and the fit's notes, as Calibrate gives them.
  CalibrationResult calibration;
  PositionEstimates positions;
};

// `known` devices that are not in the observations are left out, with a
// note. Only the joint method; the truth of the rows is not used.
Result<LocalisationResult> CalibrateWithPositions(
    const Model& model, const PairObservations& observations,
    const KnownPositions& known, const CalibrationOptions& options);

}  // namespace macrocal

#endif  // MACROCAL_LOCALISATION_H_
