// Checks of a finished fit (internal to core): results are finite or the
// fit fails, and implausible fits get a note.
#ifndef MACROCAL_CORE_SRC_RESULT_CHECKS_H_
#define MACROCAL_CORE_SRC_RESULT_CHECKS_H_

#include "macrocal/calibration.h"
#include "macrocal/model.h"
#include "macrocal/observations.h"

namespace macrocal {

// kNumerical naming what is not finite (a parameter, σ, a statistic, a
// residual), so that a fit never reports garbage as a result.
Status CheckFiniteResult(const Model& model,
                         const PairObservations& observations,
                         const CalibrationResult& result);

// Notes for fits that ran but look wrong: the model's own checks
// (Model::PlausibilityNotes), and residuals larger than the spread of the
// known answers themselves (the model predicts them worse than their mean
// would).
void AddPlausibilityNotes(const Model& model,
                          const PairObservations& observations,
                          CalibrationResult* result);

}  // namespace macrocal

#endif  // MACROCAL_CORE_SRC_RESULT_CHECKS_H_
