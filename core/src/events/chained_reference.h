// The chained reference method for event models (internal to core; see
// event_fit.h): reference broadcast synchronisation (Elson et al. 2002)
// generalised to any linear event model.
//
// Per connected component a reference device keeps its default parameters
// (the requested reference if it is there, else the device with the most
// readings; ties to the smallest id). Devices are then visited in
// breadth-first order from it (fewest hops; within a hop by id), and every
// device is fitted against one neighbour already calibrated — among those
// one hop closer, the one it shares the most events with — on the events
// the two share only: weighted least squares of
//     c_device(θ_device) = c_parent   (pair weight w_a w_b / (w_a + w_b))
// over the device's own free parameters, the parent's held at their
// values. A device whose own parameters the shared events cannot separate
// (one shared event: only offset + skew·τ is seen) has the later-declared
// parameter (or one marked hold_first) held at its default, with a note.
// Errors accumulate along the chain; the method gives no standard errors.
//
// Under the sum-to-zero policy the component is then moved along its
// declared directions: each linear one so that the deviation of the
// device's parameters from their defaults, projected on it, sums to zero,
// then the model's NormalizeGauge for the scale directions.
#ifndef MACROCAL_CORE_SRC_EVENTS_CHAINED_REFERENCE_H_
#define MACROCAL_CORE_SRC_EVENTS_CHAINED_REFERENCE_H_

#include "events/event_pairs.h"
#include "macrocal/calibration.h"
#include "macrocal/event_model.h"
#include "macrocal/event_observations.h"

namespace macrocal {

// Values, gauge, stages and notes; the statistics are left to the caller.
Result<CalibrationResult> FitChainedReference(
    const EventModel& model, const EventObservations& observations,
    const EventPairs& pairs, const CalibrationOptions& options);

}  // namespace macrocal

#endif  // MACROCAL_CORE_SRC_EVENTS_CHAINED_REFERENCE_H_
