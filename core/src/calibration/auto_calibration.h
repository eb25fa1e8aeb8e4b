// Internal to the calibration: Method::kAuto, the auto-calibration of the
// paper's §9, for models whose predictions are distances
// (Model::metric_predictions). A quadratic program over every free
// parameter (docs/auto-calibration.md):
//
//   minimise   Σ_{pairs i<j seen both ways} (d*_ij − d*_ji)²
//            + Σ_{rows with a known distance} w (d*_row − truth)²
//            + Σ_{devices, parameters} (θ − default)² / σ²
//   subject to D_ij + D_jk − D_ik ≥ 0 for every triangle and rotation,
//
// where d*_ij is the mean calibrated distance of the readings i → j, D_ij
// the mean of the two directions (or the known distance), and σ the
// model's ParameterSpec::auto_pull_sigma or the user's prior. With a known
// distance on every row there is no pull and no constraint: the program is
// the joint least-squares fit. Solved by Ipopt (solver/quadratic_program.h).
#ifndef MACROCAL_CALIBRATION_AUTO_CALIBRATION_H_
#define MACROCAL_CALIBRATION_AUTO_CALIBRATION_H_

#include "calibration/stage_solver.h"
#include "macrocal/calibration.h"
#include "macrocal/model.h"

namespace macrocal::calibration_internal {

// `rows`: the model's linearisation of `obs` at `result->values` (the
// defaults, with the user's held values written in).
Status CalibrateAuto(const Model& model, const PairObservations& obs,
                     const DesignRows& rows, const UserConstraints& user,
                     CalibrationResult* result);

}  // namespace macrocal::calibration_internal

#endif  // MACROCAL_CALIBRATION_AUTO_CALIBRATION_H_
