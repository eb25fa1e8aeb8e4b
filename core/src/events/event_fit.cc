#include "macrocal/event_fit.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include "events/chained_reference.h"
#include "events/event_pairs.h"
#include "events/event_values.h"

namespace macrocal {
namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

// Residuals against each event's weighted mean, and the statistics of the
// readings, into `result` (unknowns and priors from the pair fit).
void CountReadings(const EventObservations& obs,
                   const std::vector<double>& calibrated,
                   const CalibrationOptions& options, int64_t pair_dof,
                   EventFitResult* result) {
  result->residual.assign(obs.size(), kNan);
  double largest_weight = 1;
  if (!obs.weight.empty()) {
    largest_weight = *std::max_element(obs.weight.begin(), obs.weight.end());
  }
  double chi2 = 0, relative_sum = 0, relative_weights = 0;
  int64_t readings = 0;
  int32_t events = 0;
  for (const std::vector<int64_t>& event : obs.ByEvent()) {
    double sw = 0, swc = 0;
    int usable = 0;
    for (int64_t i : event) {
      if (std::isnan(calibrated[i])) continue;
      sw += obs.weight_of(i);
      swc += obs.weight_of(i) * calibrated[i];
      ++usable;
    }
    if (usable < 2) continue;
    ++events;
    readings += usable;
    const double mean = swc / sw;
    for (int64_t i : event) {
      if (std::isnan(calibrated[i])) continue;
      const double r = calibrated[i] - mean;
      result->residual[i] = r;
      chi2 += obs.weight_of(i) * r * r;
      relative_sum += (obs.weight_of(i) / largest_weight) * r * r;
      relative_weights += obs.weight_of(i) / largest_weight;
    }
  }
  FitStatistics& st = result->calibration.statistics;
  st.observations = readings;
  st.degrees_of_freedom = readings - events - st.unknowns + st.priors;
  st.chi2 = chi2;
  st.weighted_rss = chi2;
  st.reduced_chi2 = st.degrees_of_freedom > 0
                        ? chi2 / static_cast<double>(st.degrees_of_freedom)
                        : 0.0;
  st.rms_residual =
      relative_weights > 0 ? std::sqrt(relative_sum / relative_weights) : 0.0;
  // A posteriori standard errors were scaled by the pair system's χ²/dof.
  ParameterUncertainty& u = result->calibration.uncertainty;
  if (u.available && !options.weights_are_inverse_variances) {
    if (st.degrees_of_freedom > 0 && pair_dof > 0) {
      const double ratio = static_cast<double>(pair_dof) /
                           static_cast<double>(st.degrees_of_freedom);
      for (double& s : u.sigma) s *= std::sqrt(ratio);
      for (double& c : u.covariance) c *= ratio;
      char scale[96];
      std::snprintf(scale, sizeof(scale),
                    "a posteriori: scaled by chi2/dof = %.6g", st.reduced_chi2);
      u.scale = scale;
    } else {
      u = ParameterUncertainty();
      u.skipped_because =
          "no degrees of freedom left to estimate the noise level";
    }
  }
}

// `sum` (= an exact reading + `correction`) without the digits the double
// correction does not have: its fraction rounded to the decimal place of
// the correction's last significant digit (a relative 2.2e-16).
ExactNumber RoundedToPrecisionOf(const ExactNumber& sum, double correction) {
  if (correction == 0) return sum;
  const double ulp = std::abs(correction) * 2.2e-16;
  const int digits = std::clamp(static_cast<int>(std::floor(-std::log10(ulp))),
                                0, ExactNumber::kFractionDigits);
  int64_t unit = 1;
  for (int k = digits; k < ExactNumber::kFractionDigits; ++k) unit *= 10;
  ExactNumber out = sum;
  out.atto = (sum.atto + unit / 2) / unit * unit;
  if (out.atto >= ExactNumber::kAttoPerUnit) {
    out.atto -= ExactNumber::kAttoPerUnit;
    ++out.whole;
  }
  return out;
}

}  // namespace

Result<EventFitResult> CalibrateEvents(const EventModel& model,
                                       const EventObservations& obs,
                                       const CalibrationOptions& options) {
  if (Status s = options.Validate(); !s.ok()) return s;
  EventFitResult result;
  const EventPairs pairs = ReduceToPairs(obs);
  result.events_used = pairs.events_used;
  result.readings_used = pairs.readings_used;
  result.single_reading_events = pairs.single_reading_events;
  result.pair_rows = pairs.pairs.size();
  if (pairs.pairs.size() == 0) {
    return InvalidInput("no event is seen by two " + model.device_kind() +
                        "s: devices can only be compared through events "
                        "they share");
  }
  const EventPairModel paired(model, obs, pairs);
  int64_t pair_dof = 0;
  if (options.method == Method::kNone) {
    CalibrationResult& r = result.calibration;
    r.method = Method::kNone;
    r.gauge_policy = options.gauge;
    r.values = DefaultValues(paired, obs.devices.size());
    r.stages.push_back("none: every " + model.device_kind() +
                       " keeps its default parameters");
  } else if (options.method == Method::kJoint) {
    Result<CalibrationResult> fit = Calibrate(paired, pairs.pairs, options);
    if (!fit.ok()) return fit.status();
    result.calibration = std::move(fit).value();
    pair_dof = result.calibration.statistics.degrees_of_freedom;
    // Per pair; the per-reading residuals below replace them.
    result.calibration.residual.clear();
    result.calibration.robust_weight.clear();
  } else if (options.method == Method::kReference) {
    Result<CalibrationResult> fit =
        FitChainedReference(model, obs, pairs, options);
    if (!fit.ok()) return fit.status();
    result.calibration = std::move(fit).value();
    // The joint path adds them through the core's checks.
    for (std::string& note :
         model.PlausibilityNotes(obs, result.calibration.values)) {
      result.calibration.notes.push_back(std::move(note));
    }
  } else {
    return InvalidArgument(std::string("method '") + ToString(options.method) +
                           "' is not available for event observations "
                           "(none, reference, joint)");
  }
  Result<std::vector<double>> calibrated =
      CalibratedWithinEvents(model, obs, result.calibration.values);
  if (!calibrated.ok()) return calibrated.status();
  CountReadings(obs, *calibrated, options, pair_dof, &result);
  if (result.single_reading_events > 0) {
    result.calibration.notes.push_back(
        std::to_string(result.single_reading_events) +
        " event(s) seen by a single " + model.device_kind() +
        " determine nothing and were left out");
  }
  return result;
}

std::vector<std::optional<ExactNumber>> CalibrateReadings(
    const EventModel& model, const EventObservations& obs,
    const ParameterValues& values) {
  std::vector<std::optional<ExactNumber>> out(obs.size());
  ReadingRows rows;
  if (!model.LinearizeReadings(obs, values, &rows).ok()) return out;
  const double c = model.reading_coefficient();
  const int k = rows.num_slots();
  for (int64_t i = 0; i < obs.size(); ++i) {
    double correction = rows.offset[i];
    bool usable = true;
    for (int s = 0; s < k && usable; ++s) {
      const int slot = rows.slots[s];
      usable = values.usable(obs.device[i], slot);
      correction += rows.coefficients[static_cast<size_t>(i) * k + s] *
                    values.value(obs.device[i], slot);
    }
    if (!usable || !std::isfinite(correction)) continue;
    if (c == 1) {
      out[i] = RoundedToPrecisionOf(obs.value[i].Plus(correction), correction);
    } else if (c == 0) {
      out[i] = ExactNumber::FromDouble(correction);
    } else {
      out[i] =
          ExactNumber::FromDouble(c * obs.value[i].ToDouble() + correction);
    }
  }
  return out;
}

}  // namespace macrocal
