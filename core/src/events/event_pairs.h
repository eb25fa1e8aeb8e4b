// The exact reduction of event readings to pairs of readings (internal to
// core), and the pair Model that fits an EventModel through them.
//
// An event e read by devices i = 1..k (calibrated values c_i(θ), weights
// w_i) with unknown stimulus T_e contributes Σ w_i (c_i − T_e)² to least
// squares over readings. Eliminating T_e (its optimum is the weighted mean
// of the c_i) leaves Σ_{i<j} (w_i w_j / W)(c_i − c_j)², W = Σ w_i: least
// squares over all k(k−1)/2 pairs of readings, pair weight w_i w_j / W (1/k
// for unit weights), gives exactly the parameters of the event-level fit,
// its χ² and its cofactor matrix. Only the degrees of freedom differ, which
// the event fit counts itself (event_fit.h). Events with one reading have no
// pair: they determine nothing and are counted, not used.
#ifndef MACROCAL_CORE_SRC_EVENTS_EVENT_PAIRS_H_
#define MACROCAL_CORE_SRC_EVENTS_EVENT_PAIRS_H_

#include <cstdint>
#include <string>
#include <vector>

#include "macrocal/event_model.h"
#include "macrocal/event_observations.h"
#include "macrocal/model.h"
#include "macrocal/observations.h"

namespace macrocal {

struct EventPairs {
  // source = device of the first reading, target = of the second; the
  // reference (the pair's known answer) is 0: the two should agree.
  PairObservations pairs;
  std::vector<int64_t> first, second;  // reading indices, first < second
  std::vector<int32_t> event;          // per pair
  int64_t readings_used = 0;           // readings in events with ≥ 2
  int32_t events_used = 0;
  int32_t single_reading_events = 0;
};

EventPairs ReduceToPairs(const EventObservations& observations);

// An EventModel seen as a pair model over ReduceToPairs(observations): a
// pair row predicts c_second − c_first with target 0. Both endpoints carry
// the same slots, so both roles are the device kind.
class EventPairModel : public Model {
 public:
  EventPairModel(const EventModel& model, const EventObservations& readings,
                 const EventPairs& pairs);

  std::string name() const override { return model_.name(); }
  std::vector<std::string> roles() const override {
    return {model_.device_kind(), model_.device_kind()};
  }
  const std::vector<ParameterSpec>& parameters() const override {
    return model_.parameters();
  }
  PairColumns columns() const override { return {}; }
  std::vector<GaugeDirection> declared_gauge() const override {
    return model_.declared_gauge();
  }
  ParameterConstraints constraints() const override {
    return model_.constraints();
  }
  nlohmann::json options() const override { return model_.options(); }
  Status Linearize(const PairObservations& observations,
                   const ParameterValues& at, DesignRows* rows) const override;
  bool nonlinear() const override { return model_.nonlinear(); }
  // Per pair: c_second − c_first (NaN where a parameter is not usable).
  std::vector<double> Calibrate(const PairObservations& observations,
                                const ParameterValues& values) const override;
  std::string calibrated_unit() const override { return model_.unit(); }
  void NormalizeGauge(const std::vector<int32_t>& devices,
                      ParameterValues* values) const override {
    model_.NormalizeGauge(readings_.devices, devices, values);
  }
  std::vector<std::string> PlausibilityNotes(
      const PairObservations& observations,
      const ParameterValues& values) const override;

 private:
  const EventModel& model_;
  const EventObservations& readings_;
  const EventPairs& pairs_;
};

}  // namespace macrocal

#endif  // MACROCAL_CORE_SRC_EVENTS_EVENT_PAIRS_H_
