// Model: the plugin interface. A model says what parameters each device has,
// how one observation is predicted from them, which directions of parameter
// space the data can never see (its declared gauge), and how a raw reading is
// turned into a calibrated one (the calibration function).
//
// Conventions
// - Every device carries the same parameter vector θ_d (slots 0..P-1). Each
//   slot belongs to one role: the parameter only enters observations in which
//   the device plays that role (e.g. tx_* when transmitting).
// - A model linearises each observation i into
//       prediction_i = offset_i + Σ_k coefficient_{i,k} · θ[device(i, k),
//       slot_k]
//   with the same term layout (endpoint, slot) for every row, and a target
//   value the prediction should match. Residual = prediction − target. For a
//   model linear in θ the linearisation is exact and `at` is ignored. A
//   nonlinear model (nonlinear() true) returns the first-order Taylor
//   expansion at `at`: coefficients J = ∂f/∂θ at `at` and offset = f(at) −
//   J·θ(at), so that the prediction is exact at `at`; the core then iterates
//   (Gauss–Newton with step halving, calibration.h).
// - Linearize is called once per batch of observations, never per row, so the
//   assembly does no per-observation virtual calls.
// - A declared gauge direction is a per-slot coefficient vector g: adding
//   c·g to θ_d of every device of a connected component leaves every
//   prediction unchanged. The core checks the declaration numerically.
// - A declared *scale* gauge direction (GaugeDirection::scale) is one along
//   which the predictions do not stay unchanged but all residuals scale
//   together (x ↦ λx in homogeneous coordinates, e.g. every clock's offset
//   and rate multiplied by λ): least squares would slide along it to the
//   trivial solution λ = 0. The core never verifies it; it pins, in every
//   connected component, the reference device's first slot with a nonzero
//   coefficient at its current value (whatever the gauge policy) unless a
//   slot it moves is held by the user or has a prior there (which fixes the
//   scale), and under the sum-to-zero policy then calls
//   Model::NormalizeGauge so the model can move the component along its
//   gauge orbit to its canonical (e.g. mean-of-devices) representative.
#ifndef MACROCAL_MODEL_H_
#define MACROCAL_MODEL_H_

#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "macrocal/observations.h"
#include "macrocal/parameter_values.h"
#include "macrocal/status.h"

namespace macrocal {

struct ParameterSpec {
  std::string name;          // e.g. "tx_bias"
  std::string unit;          // e.g. "m", "1" for dimensionless
  double default_value = 0;  // the value of an uncalibrated device
  int role = 0;              // 0 or 1: which endpoint of an observation
  std::string description;
  // When the data cannot separate a device's parameters (one distance seen),
  // parameters with this flag are held at their default first; among equals
  // the later-declared one is held.
  bool hold_first = false;
  // The open interval (plausible_min, plausible_max) of physically plausible
  // values (e.g. a gain > 0: plausible_min = 0). The core counts estimated
  // values outside it, and values whose σ exceeds their distance to a finite
  // bound, as implausible (CalibrationResult::implausible). Default: any.
  double plausible_min = -std::numeric_limits<double>::infinity();
  double plausible_max = std::numeric_limits<double>::infinity();
  // Auto-calibration (Method::kAuto): the standard deviation of the default
  // pull toward default_value, in the parameter's unit: the term
  // (θ − default)² / σ² per device joins the program's objective, whose
  // other terms are squared distances in the calibrated unit. 0: no pull.
  // A --prior on the parameter replaces it.
  double auto_pull_sigma = 0;
  // Auto-calibration without any known distance: hold the parameter's mean
  // over the devices at default_value. For the parameters that set the
  // scale of the calibrated value (a gain), which no symmetric pair and no
  // triangle sees: without it the pulls alone let them collapse toward 0.
  bool auto_mean_at_default = false;
};

// The index of the parameter named `name` in `specs`, or -1.
inline int FindParameter(const std::vector<ParameterSpec>& specs,
                         const std::string& name) {
  for (size_t s = 0; s < specs.size(); ++s) {
    if (specs[s].name == name) return static_cast<int>(s);
  }
  return -1;
}

struct GaugeDirection {
  std::string description;           // e.g. "tx_bias + c, rx_bias − c"
  std::vector<double> coefficients;  // one per slot
  // A scale gauge (see the header comment): coefficients only say which
  // slots it moves; the first nonzero one is pinned at the reference device.
  bool scale = false;
};

// Restrictions a model's options put on the parameters of every device.
struct ParameterConstraints {
  std::vector<std::vector<int>> tied_slots;  // groups of slots forced equal
  std::vector<int> fixed_slots;              // held at their default value
  // Slots with one value for all devices (one unknown shared by the whole
  // network, e.g. a propagation constant). A stage that fixes the slot for
  // any device fixes it for all.
  std::vector<int> shared_slots;
};

// A column a model reads when it is there, only to advise: when its values
// spread widely (the 5th to the 95th percentile over the rows fitted span
// at least `wide_spread`, in `unit`) and the fit's residuals correlate with
// it (|Spearman rho| >= 0.3), the fit has a note with `advice`. E.g. the
// received signal strength of a radio range.
struct DiagnosticColumn {
  std::string name;
  std::string unit;
  double wide_spread = 0;
  std::string advice;
};

// How a pair observation is laid out in a CSV file.
struct PairColumns {
  std::string source = "source";
  std::string target = "target";
  std::string value = "value";
  std::string reference = "reference";  // optional column
  std::string weight = "weight";        // optional column
  bool reference_must_be_positive = false;
  // Columns read when the file has them, only to advise (DiagnosticColumn).
  std::vector<DiagnosticColumn> diagnostics;
};

// A model's own part of the readable fit report: lines after the notes
// (e.g. the formula its parameters follow) and extra columns of the device
// table (e.g. a clock's centre), one text per device.
struct ReportSection {
  std::vector<std::string> lines;
  std::vector<std::string> column_names;
  std::vector<std::vector<std::string>> columns;  // per column, per device
};

// A quantity derived from each device's parameters (Model::Derived).
struct DerivedQuantity {
  std::string name;  // e.g. "tx_delay"
  std::string unit;  // e.g. "counts"
  std::string description;
  // Written rounded to the nearest integer (a register value); the JSON
  // parameter file keeps the unrounded value too.
  bool integer = false;
  std::vector<double> value;  // per device; NaN: not available
  std::vector<double> sigma;  // per device; NaN: no standard error

  // Whether value x can be written: finite, and for an integer quantity
  // within ±2^53 (exactly an int64; beyond, rounding is meaningless and
  // llround undefined): otherwise it is reported as not available.
  bool Writable(double x) const {
    return std::isfinite(x) && (!integer || std::abs(x) <= 9007199254740992.0);
  }
};

struct DerivedQuantities {
  std::vector<DerivedQuantity> quantities;
  // How they are derived and what they leave out, for the report.
  std::vector<std::string> notes;
};

// Covariance of slots a and b of device d; NaN without standard errors.
using SlotCovariance = std::function<double(int32_t device, int a, int b)>;

// What a fit knows of each device, for a model's summary table
// (EventModel::SourcesTable).
struct DeviceSummary {
  const DeviceRegistry* devices = nullptr;
  const ParameterValues* values = nullptr;
  SlotCovariance covariance;
  std::vector<int64_t> readings;      // per device: readings fitted
  std::vector<double> last_residual;  // per device: of its last reading
                                      // in input order (NaN: none)
  std::string residual_unit;
};

struct Term {
  int endpoint;  // 0: source device of the row, 1: target device
  int slot;
};

struct DesignRows {
  std::vector<Term> terms;           // same for every row
  std::vector<double> coefficients;  // rows × terms, row-major
  std::vector<double> offset;        // one per row
  std::vector<double> target;        // one per row (empty if no target)
  int num_terms() const { return static_cast<int>(terms.size()); }
};

class Model {
 public:
  virtual ~Model() = default;

  virtual std::string name() const = 0;
  // Human names of the two roles, e.g. {"transmitter", "receiver"}.
  virtual std::vector<std::string> roles() const = 0;
  virtual const std::vector<ParameterSpec>& parameters() const = 0;
  virtual PairColumns columns() const = 0;
  virtual std::vector<GaugeDirection> declared_gauge() const = 0;
  virtual ParameterConstraints constraints() const { return {}; }
  // Options in force, for the output file (e.g. {"tie_tx_rx": true}).
  virtual nlohmann::json options() const { return nlohmann::json::object(); }

  // Linearises all observations (see the header comment). Fails with a clear
  // status when the observations lack what the model needs (e.g. no truth).
  virtual Status Linearize(const PairObservations& observations,
                           const ParameterValues& at,
                           DesignRows* rows) const = 0;

  // True when the prediction is not linear in θ (see the header comment).
  virtual bool nonlinear() const { return false; }
  // True when a row's prediction is its calibrated value and that value is
  // a distance between its two devices: the same both ways and bound by the
  // triangle inequality. Auto-calibration (Method::kAuto) needs it.
  virtual bool metric_predictions() const { return false; }
  // True when a row's known answer (PairObservations::reference) is the
  // distance between its two devices, in the model's distance unit: joint
  // localisation (localisation.h) then replaces it by the distance between
  // the devices' estimated positions.
  virtual bool reference_is_distance() const { return false; }
  // ∂residual_i/∂reference_i of every row at `at` (residual = prediction −
  // target, both of which may depend on the reference), for joint
  // localisation. Default: central differences of Linearize, with a step
  // of 1e-6·|reference|; a model that knows it exactly overrides it.
  virtual Status ReferenceSlopes(const PairObservations& observations,
                                 const ParameterValues& at,
                                 std::vector<double>* slopes) const;
  // Starting values of a nonlinear model's joint fit, written over `values`
  // (which hold the defaults). The default keeps the defaults.
  virtual Status InitialValues(const PairObservations& /*observations*/,
                               ParameterValues* /*values*/) const {
    return Status::Ok();
  }

  // The values a nonlinear model's joint fit restarts from when its
  // linearisation at InitialValues is singular beyond the declared gauge
  // (calibration.h), written over `values` (which hold the defaults).
  // Default: the defaults.
  virtual Status RestartValues(const PairObservations& /*observations*/,
                               ParameterValues* /*values*/) const {
    return Status::Ok();
  }

  // The calibration function: the calibrated reading of every observation
  // under `values`; NaN where a parameter it needs is not identified.
  virtual std::vector<double> Calibrate(
      const PairObservations& observations,
      const ParameterValues& values) const = 0;
  // The unit of a calibrated reading (e.g. "m").
  virtual std::string calibrated_unit() const = 0;
  // The unit of the fit's residuals (prediction − target), when the model is
  // fitted to something other than its calibrated value (e.g. "dB" for a
  // model fitted to readings in dBm whose calibrated value is a distance).
  virtual std::string residual_unit() const { return calibrated_unit(); }

  // Models with a scale gauge direction: maps the values of one connected
  // component (`devices`) along the gauge orbit to the model's canonical
  // representative; called by the core under the sum-to-zero policy after
  // the solve (values only; statuses stay). Default: nothing to do.
  // A parameter with status kHeld is a convention, not an estimate (the
  // data cannot separate it from its device's other parameters): the
  // canonical point must be defined without it (so that it does not depend
  // on the held value); the core then moves each held parameter back to
  // its held value along the direction the data cannot see, so the held
  // value is the one reported and no prediction changes. The core does not
  // call it on a component where the user holds a value or gives a prior
  // (the scale then stays pinned at the reference device).
  virtual void NormalizeGauge(const std::vector<int32_t>& devices,
                              ParameterValues* values) const {
    (void)devices;
    (void)values;
  }

  // Notes for a fit whose values look physically wrong (e.g. a path-loss
  // exponent of the wrong sign): what looks wrong and what to check. The
  // core adds them to the fit's notes. Default: none.
  virtual std::vector<std::string> PlausibilityNotes(
      const PairObservations& observations,
      const ParameterValues& values) const {
    (void)observations;
    (void)values;
    return {};
  }

  // The model's part of the text report (ReportSection). Default: none.
  virtual ReportSection Report(const DeviceRegistry& devices,
                               const ParameterValues& values) const {
    (void)devices;
    (void)values;
    return {};
  }

  // Quantities per device derived from its parameters in a unit the user
  // needs elsewhere (DerivedQuantities, e.g. values to write into a
  // device's registers), written beside the parameters in the text report and
  // the parameter files. `covariance(d, a, b)`: of slots a and b of device d,
  // NaN without standard errors. Default: none.
  virtual DerivedQuantities Derived(const DeviceRegistry& devices,
                                    const ParameterValues& values,
                                    const SlotCovariance& covariance) const {
    (void)devices;
    (void)values;
    (void)covariance;
    return {};
  }

  int num_parameters() const { return static_cast<int>(parameters().size()); }
  int SlotIndex(const std::string& parameter_name) const;
};

}  // namespace macrocal

#endif  // MACROCAL_MODEL_H_
