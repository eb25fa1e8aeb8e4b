// Comparing methods on event observations: how well the calibrated readings
// of one event agree, on the events fitted and on events held out.
//
// Folds are formed by event: every reading of an event is in one fold, so
// an event is never both fitted and tested. Random folds (seeded) flatter a
// model when readings close in time are correlated; blocked folds cut the
// events, in order (their mean order value when the input has an order
// column, else their first appearance), into contiguous blocks.
//
// The error of a method is the difference of the calibrated readings of
// every pair of devices that saw one event (clocks: the synchronisation
// error; sensors: their disagreement), in the model's unit; pairs whose
// devices the training events cannot calibrate have no value (coverage).
// With a truth column, also the error of every calibrated reading against
// the event's truth after one map of the calibrated scale onto the true one
// per connected component (offset, and scale when the model declares a scale
// gauge), fitted over the component's readings evaluated: each component's
// gauge is a convention the truth does not share.
#ifndef MACROCAL_EVENT_COMPARISON_H_
#define MACROCAL_EVENT_COMPARISON_H_

#include <cstdint>
#include <string>
#include <vector>

#include "macrocal/calibration.h"
#include "macrocal/event_model.h"
#include "macrocal/event_observations.h"
#include "macrocal/metrics.h"

namespace macrocal {

struct EventComparisonOptions {
  std::vector<Method> methods = {Method::kNone, Method::kReference,
                                 Method::kJoint};
  CalibrationOptions calibration;  // method field ignored
  int folds = 5;                   // < 2: no held-out evaluation
  bool blocked = false;
  uint64_t seed = 1;
};

struct EventMethodComparison {
  Method method;
  bool ok = true;
  std::string message;          // why the method failed on the full data
  ErrorSummary train, heldout;  // pairwise differences within events
  // Against the truth (when there is one).
  ErrorSummary truth_train, truth_heldout;
  int failed_folds = 0;
};

// The fold (0..folds−1) of every event.
std::vector<int> AssignEventFolds(const EventObservations& observations,
                                  int folds, uint64_t seed, bool blocked);

Result<std::vector<EventMethodComparison>> CompareEventMethods(
    const EventModel& model, const EventObservations& observations,
    const EventComparisonOptions& options);

}  // namespace macrocal

#endif  // MACROCAL_EVENT_COMPARISON_H_
