#include "macrocal/fit_request.h"

#include <algorithm>
#include <chrono>

#include "macrocal/event_fit.h"
#include "macrocal/faults.h"
#include "macrocal/localisation.h"
#include "macrocal/number_format.h"
#include "requests/fit_advice.h"

namespace macrocal {
namespace {

// Event models: the model re-created with the options the readings give
// (a clock's centres).
Status CompleteOptions(const Registry& registry, const std::string& model_name,
                       const EventObservations& events, ModelInstance* model) {
  Result<nlohmann::json> filled = model->event->OptionsFromData(events);
  if (!filled.ok()) return filled.status();
  Result<ModelInstance> refit = CreateModel(registry, model_name, *filled);
  if (!refit.ok()) return refit.status();
  *model = std::move(refit).value();
  return Status::Ok();
}

}  // namespace

Result<FitOutcome> Fit(const Registry& registry, const FitRequest& request) {
  const std::string& model_name =
      request.model.empty() ? registry.default_model() : request.model;
  Result<ModelInstance> model =
      CreateModel(registry, model_name, request.model_options);
  if (!model.ok()) return model.status();
  CalibrationOptions options = request.calibration;
  if (!request.method_given) options.method = model->plugin->methods.front();
  if (Status s = CheckMethod(*model->plugin, options.method); !s.ok()) return s;
  if (Status s = options.Validate(); !s.ok()) return s;
  if (request.exclude_faults && request.aggregate != Aggregation::kNone) {
    return InvalidArgument(
        "fault exclusion leaves out input rows; it cannot be combined with "
        "aggregating repeated measurements");
  }
  const bool localise = !request.positions.empty();
  if (localise) {
    if (model->kind() != ObservationKind::kPairs) {
      return InvalidArgument("--positions is for pair models; model '" +
                             model_name + "' reads events");
    }
    if (request.exclude_faults) {
      return InvalidArgument(
          "--positions cannot be combined with fault exclusion, which fits "
          "against the truth");
    }
  }
  DatasetOptions read;
  // Pair models fit to their known answers (so does fault detection), except
  // for the auto-calibration, which uses them when there are; for event
  // models a truth is for evaluation only.
  read.require_truth =
      model->kind() == ObservationKind::kPairs && !localise &&
      ((options.method != Method::kNone && options.method != Method::kAuto) ||
       request.exclude_faults.has_value());
  read.allow_missing_truth = options.method == Method::kAuto || localise;
  read.keep_raw_rows = request.keep_input_rows;
  read.where = request.where;
  read.progress = request.progress;
  options.progress = request.progress;
  using Clock = std::chrono::steady_clock;
  auto seconds_since = [](Clock::time_point t) {
    return std::chrono::duration<double>(Clock::now() - t).count();
  };
  Clock::time_point t0 = Clock::now();
  Result<Dataset> data = ReadDataset(*model, request.input, read);
  if (!data.ok()) return data.status();
  FitOutcome out;
  out.timings.read_seconds = seconds_since(t0);
  out.input_rows = data->size();
  if (model->kind() == ObservationKind::kEvents) {
    if (Status s = CompleteOptions(registry, model_name, data->events, &*model);
        !s.ok()) {
      return s;
    }
  }
  if (request.exclude_faults) {
    Result<FaultReport> report =
        DetectFaults(*model, *data, request, *request.exclude_faults);
    if (!report.ok()) return report.status();
    std::vector<uint8_t> keep(report->excluded.size());
    for (size_t i = 0; i < keep.size(); ++i) keep[i] = !report->excluded[i];
    if (model->kind() == ObservationKind::kPairs) {
      data->pairs = data->pairs.Subset(keep);
    } else {
      // The options from the readings kept, as a fit of the file without
      // the excluded rows would have them.
      data->events = data->events.Subset(keep);
      Result<ModelInstance> fresh =
          CreateModel(registry, model_name, request.model_options);
      if (!fresh.ok()) return fresh.status();
      if (Status s =
              CompleteOptions(registry, model_name, data->events, &*fresh);
          !s.ok()) {
        return s;
      }
      model = std::move(fresh);
    }
    out.faults = std::make_shared<const FaultReport>(std::move(report).value());
  }
  std::string aggregation_note;
  if (request.aggregate != Aggregation::kNone) {
    if (model->kind() != ObservationKind::kPairs) {
      return InvalidArgument(
          "aggregating repeated measurements is for pair models; model '" +
          model_name + "' reads events");
    }
    AggregatedObservations grouped =
        AggregateRepeatedObservations(data->pairs, request.aggregate);
    std::vector<double> sd = grouped.within_sd;
    std::nth_element(sd.begin(),
                     sd.begin() + static_cast<std::ptrdiff_t>(sd.size() / 2),
                     sd.end());
    aggregation_note =
        "aggregate " + std::string(ToString(request.aggregate)) + ": " +
        std::to_string(data->pairs.size()) + " rows became " +
        std::to_string(grouped.observations.size()) +
        " pair observations; median within-pair SD of the readings " +
        FormatSignificant(sd.empty() ? 0.0 : sd[sd.size() / 2], 4) +
        " (unit of " + model->pair->columns().value + ")";
    data->pairs = std::move(grouped.observations);
    out.aggregated = true;
  }
  if (Status s = AddConstraints(request.constraints, *model, data->devices(),
                                &options);
      !s.ok()) {
    return s;
  }
  std::optional<KnownPositions> known;
  if (localise) {
    Result<KnownPositions> k = ReadPositions(request.positions);
    if (!k.ok()) return k.status();
    known = std::move(k).value();
  }
  t0 = Clock::now();
  if (localise) {
    Result<LocalisationResult> r =
        CalibrateWithPositions(*model->pair, data->pairs, *known, options);
    if (!r.ok()) return r.status();
    out.result = std::move(r->calibration);
    out.positions = std::move(r->positions);
    out.residual = out.result.residual;
  } else if (model->kind() == ObservationKind::kPairs) {
    Result<CalibrationResult> r = Calibrate(*model->pair, data->pairs, options);
    if (!r.ok()) return r.status();
    out.result = std::move(r).value();
    out.residual = out.result.residual;
  } else {
    // Events become pairs first (CalibrateEvents then calls Calibrate).
    ReportProgress(options.progress, "assembling", 0.0);
    Result<EventFitResult> r =
        CalibrateEvents(*model->event, data->events, options);
    if (!r.ok()) return r.status();
    out.result = std::move(r->calibration);
    out.residual = std::move(r->residual);
    out.events.readings_used = r->readings_used;
    out.events.events = data->events.num_events();
    out.events.events_used = r->events_used;
    out.events.single_reading_events = r->single_reading_events;
    out.events.pair_rows = r->pair_rows;
  }
  out.timings.fit_seconds = seconds_since(t0);
  if (!aggregation_note.empty()) out.result.notes.push_back(aggregation_note);
  for (std::string& note :
       HeavyTailAdvice(out.residual, options.loss, model->residual_unit(),
                       model->kind() == ObservationKind::kPairs)) {
    out.result.notes.push_back(std::move(note));
  }
  if (model->pair && !out.aggregated && !localise) {
    for (std::string& note : DiagnosticAdvice(
             *data, out.residual, model->pair->columns().diagnostics)) {
      out.result.notes.push_back(std::move(note));
    }
  }
  out.model = std::move(model).value();
  out.data = std::move(data).value();
  return out;
}

}  // namespace macrocal
