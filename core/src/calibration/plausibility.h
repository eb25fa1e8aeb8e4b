// Implausible values (internal to core): estimated parameter values checked
// against the plausible range their model declares (ParameterSpec::
// plausible_min/max, an open interval). Two kinds, each per parameter:
//   outside    the value lies outside the range (a negative gain);
//   uncertain  the value lies inside but its σ (when computed) exceeds its
//              distance to a finite bound of the range (a gain of 0.1 ± 0.3).
// Only parameters with status estimated are checked.
#ifndef MACROCAL_CALIBRATION_PLAUSIBILITY_H_
#define MACROCAL_CALIBRATION_PLAUSIBILITY_H_

#include "macrocal/calibration.h"
#include "macrocal/model.h"
#include "macrocal/observations.h"

namespace macrocal::calibration_internal {

// Fills result->implausible (one entry per kind and parameter, with the
// count and the worst devices) and adds one note per entry suggesting a
// prior on the parameter or more observations.
void CheckPlausibleValues(const Model& model,
                          const PairObservations& observations,
                          CalibrationResult* result);

}  // namespace macrocal::calibration_internal

#endif  // MACROCAL_CALIBRATION_PLAUSIBILITY_H_
