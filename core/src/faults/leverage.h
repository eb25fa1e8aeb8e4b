// Leverages of a least-squares fit (internal to core/src/faults): the
// diagonal of the hat matrix, h_ii = w_i a_iᵀ (AᵀWA)⁻¹ a_i, over the
// unknowns the fit estimated (parameters with status estimated, tied and
// shared slots as one unknown). The fit must leave no gauge freedom among
// them (a reference gauge): the hat matrix itself does not depend on the
// gauge, and the entries of (AᵀWA)⁻¹ come from a selected inversion of its
// sparse Cholesky factor, never a dense inverse.
#ifndef MACROCAL_CORE_SRC_FAULTS_LEVERAGE_H_
#define MACROCAL_CORE_SRC_FAULTS_LEVERAGE_H_

#include <vector>

#include "macrocal/calibration.h"
#include "macrocal/event_model.h"
#include "macrocal/event_observations.h"
#include "macrocal/model.h"
#include "macrocal/observations.h"
#include "macrocal/status.h"

namespace macrocal::faults_internal {

// Per pair observation; NaN where the fit did not use it (residual NaN).
Result<std::vector<double>> PairLeverages(const Model& model,
                                          const PairObservations& obs,
                                          const CalibrationResult& fit);

// Per reading, in the event-level least squares with every event's
// stimulus an unknown: h_ii = w_i / W_e + w_i ãᵢᵀ C ãᵢ, ãᵢ the reading's
// row less the weighted mean row of its event (the stimulus eliminated).
// NaN where `residual` is NaN.
Result<std::vector<double>> EventLeverages(const EventModel& model,
                                           const EventObservations& obs,
                                           const CalibrationResult& fit,
                                           const std::vector<double>& residual);

}  // namespace macrocal::faults_internal

#endif  // MACROCAL_CORE_SRC_FAULTS_LEVERAGE_H_
