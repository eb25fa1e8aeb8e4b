// EventModel: the plugin interface of models whose observations are events
// (event_observations.h): several devices read one shared stimulus.
//
// Conventions
// - Every device carries the same parameter vector θ_d (slots 0..P-1; the
//   ParameterSpec roles are all 0: a device plays one part, reading).
// - The model gives every reading's calibrated value, linearised:
//       calibrated_i = c · value_i + offset_i + Σ_k coefficient_ik · θ[d_i,
//       slot_k]
//   with the reading coefficient c a constant of the model (0 or 1: a clock's
//   global time is its local time plus corrections, c = 1; a temperature
//   sensor's calibrated value is offset + gain · value, c = 0, the value
//   entering through the gain's coefficient). The core forms c·value_i from
//   the exact reading (exact_number.h), so that 19-digit timestamps lose no
//   digit: only differences of readings of one event, and of a reading and
//   a truth, are ever rounded to a double. For a linear model `at` is
//   ignored; a nonlinear one returns the first-order expansion at `at`.
// - Readings of one event saw the same stimulus: the fit makes the
//   calibrated readings of every event agree. Least squares over readings
//   with each event's stimulus as a nuisance unknown is solved exactly by
//   the core's pair machinery (event_fit.h).
// - The declared gauge (model.h): directions that leave every difference of
//   calibrated readings unchanged (offset + c for every device), and scale
//   directions (every calibrated value times λ: a clock's global time, a
//   temperature scale), which the core pins and then maps to the model's
//   canonical representative with NormalizeGauge.
#ifndef MACROCAL_EVENT_MODEL_H_
#define MACROCAL_EVENT_MODEL_H_

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "macrocal/event_observation_io.h"
#include "macrocal/event_observations.h"
#include "macrocal/model.h"
#include "macrocal/parameter_values.h"
#include "macrocal/status.h"

namespace macrocal {

// The linearised calibrated value of every reading (see the header
// comment): the same slots for every reading.
struct ReadingRows {
  std::vector<int> slots;
  std::vector<double> coefficients;  // readings × slots, row-major
  std::vector<double> offset;        // one per reading
  int num_slots() const { return static_cast<int>(slots.size()); }
};

class EventModel {
 public:
  virtual ~EventModel() = default;

  virtual std::string name() const = 0;
  // What a device is, e.g. "clock" or "sensor".
  virtual std::string device_kind() const = 0;
  virtual const std::vector<ParameterSpec>& parameters() const = 0;
  virtual EventColumns columns() const = 0;
  virtual std::vector<GaugeDirection> declared_gauge() const = 0;
  virtual ParameterConstraints constraints() const { return {}; }
  // Options in force, stored with the parameters (the model is re-created
  // from them to apply the parameters).
  virtual nlohmann::json options() const { return nlohmann::json::object(); }
  // The options completed from the data, e.g. every clock's centre: the fit
  // re-creates the model with them. Default: options().
  virtual Result<nlohmann::json> OptionsFromData(
      const EventObservations& observations) const {
    (void)observations;
    return options();
  }

  // c of the header comment.
  virtual double reading_coefficient() const = 0;
  virtual Status LinearizeReadings(const EventObservations& observations,
                                   const ParameterValues& at,
                                   ReadingRows* rows) const = 0;
  virtual bool nonlinear() const { return false; }

  // The unit of readings and calibrated values, e.g. "ns" or "°C".
  virtual std::string unit() const = 0;

  // As Model::NormalizeGauge (scale gauges); `registry` names the device
  // indices.
  virtual void NormalizeGauge(const DeviceRegistry& registry,
                              const std::vector<int32_t>& devices,
                              ParameterValues* values) const {
    (void)registry;
    (void)devices;
    (void)values;
  }
  // As Model::PlausibilityNotes.
  virtual std::vector<std::string> PlausibilityNotes(
      const EventObservations& observations,
      const ParameterValues& values) const {
    (void)observations;
    (void)values;
    return {};
  }

  // As Model::Report.
  virtual ReportSection Report(const DeviceRegistry& devices,
                               const ParameterValues& values) const {
    (void)devices;
    (void)values;
    return {};
  }

  // A summary table of the devices for the text report (one line per
  // entry, header first; DeviceSummary): e.g. each device's parameters
  // with their σ, its readings and its last residual.
  // Default: none.
  virtual std::vector<std::string> SourcesTable(
      const DeviceSummary& summary) const {
    (void)summary;
    return {};
  }

  int num_parameters() const { return static_cast<int>(parameters().size()); }
  int SlotIndex(const std::string& parameter_name) const;
};

}  // namespace macrocal

#endif  // MACROCAL_EVENT_MODEL_H_
