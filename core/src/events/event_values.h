// Calibrated values of event readings in doubles that stay small (internal
// to core): each reading relative to a base that is exact.
#ifndef MACROCAL_CORE_SRC_EVENTS_EVENT_VALUES_H_
#define MACROCAL_CORE_SRC_EVENTS_EVENT_VALUES_H_

#include <vector>

#include "macrocal/event_model.h"
#include "macrocal/event_observations.h"
#include "macrocal/parameter_values.h"
#include "macrocal/status.h"

namespace macrocal {

// Every reading's calibrated value minus c·(the value of its event's first
// reading), c the model's reading coefficient: differences of these within
// an event are differences of calibrated values. NaN where a parameter it
// needs is not usable.
Result<std::vector<double>> CalibratedWithinEvents(
    const EventModel& model, const EventObservations& observations,
    const ParameterValues& values);

// Every reading's calibrated value minus its event's truth (the
// observations must have truth); NaN where not usable.
Result<std::vector<double>> CalibratedMinusTruth(
    const EventModel& model, const EventObservations& observations,
    const ParameterValues& values);

}  // namespace macrocal

#endif  // MACROCAL_CORE_SRC_EVENTS_EVENT_VALUES_H_
