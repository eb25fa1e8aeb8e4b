// Calibrating event models (event_model.h): every device's parameters from
// readings of shared stimuli, with the stimuli as nuisance unknowns.
//
// Methods (CalibrationOptions::method)
//   none       every device keeps its default parameters
//   joint      least squares over every reading with every event's stimulus
//              eliminated (exactly, events/event_pairs.h), through the
//              core's pair machinery: gauge, holds, priors, robust losses
//              and standard errors as for pair models
//   reference  chained reference calibration (reference broadcast
//              synchronisation, Elson et al. 2002): per connected component
//              a reference device keeps its defaults, and every other device
//              is fitted against one neighbour already calibrated, on the
//              events the two share only, outwards in breadth-first order
//              (fewest hops, then most shared events); errors accumulate
//              along the chain
//
// What the reduction to pairs hides is counted here, per reading:
// - degrees of freedom = readings − events − estimated unknowns + priors
//   (over the events with at least two usable readings);
// - each reading's residual, its calibrated value minus its event's
//   estimated stimulus (the weighted mean of the event's calibrated
//   readings), in the model's unit;
// - events with a single reading determine nothing: dropped and counted.
#ifndef MACROCAL_EVENT_FIT_H_
#define MACROCAL_EVENT_FIT_H_

#include <cstdint>
#include <optional>
#include <vector>

#include "macrocal/calibration.h"
#include "macrocal/event_model.h"
#include "macrocal/event_observations.h"
#include "macrocal/exact_number.h"

namespace macrocal {

struct EventFitResult {
  // Values, gauge, notes, standard errors. The statistics are those of the
  // readings: observations = readings used, degrees_of_freedom as above,
  // rms_residual over the per-reading residuals, χ² = Σ w r² (the same as
  // the pair system's), and the a posteriori standard errors scaled by this
  // χ²/dof.
  CalibrationResult calibration;
  int64_t readings_used = 0;
  int32_t events_used = 0;
  int32_t single_reading_events = 0;
  int64_t pair_rows = 0;  // rows of the reduced pair system
  // Per reading (input order); NaN where not used (a device parameter not
  // usable, or fewer than two usable readings in the event).
  std::vector<double> residual;
};

Result<EventFitResult> CalibrateEvents(const EventModel& model,
                                       const EventObservations& observations,
                                       const CalibrationOptions& options);

// The calibrated value of every reading under `values` (exact: the model's
// reading coefficient times the exact reading plus a double correction);
// nullopt where a parameter it needs is not usable.
std::vector<std::optional<ExactNumber>> CalibrateReadings(
    const EventModel& model, const EventObservations& observations,
    const ParameterValues& values);

}  // namespace macrocal

#endif  // MACROCAL_EVENT_FIT_H_
