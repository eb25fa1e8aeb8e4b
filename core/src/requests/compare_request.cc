#include "macrocal/compare_request.h"

#include <cstdio>
#include <sstream>

#include "macrocal/comparison.h"
#include "macrocal/dataset.h"
#include "macrocal/event_comparison.h"
#include "macrocal/memory_input.h"
#include "macrocal/model_instance.h"
#include "macrocal/number_format.h"
#include "macrocal/version.h"

namespace macrocal {
namespace {

std::string Percent(double v) { return FormatFixed(100 * v, 1) + " %"; }

nlohmann::ordered_json SummaryJson(const ErrorSummary& s) {
  const auto number = [](double v) {
    return std::isnan(v) ? nlohmann::ordered_json(nullptr)
                         : nlohmann::ordered_json(v);
  };
  return {{"avg_rel_error", number(s.avg_rel_error)},
          {"rmse", s.rmse},
          {"mean_abs_error", s.mean_abs_error},
          {"median_abs_error", s.median_abs_error},
          {"p95_abs_error", s.p95_abs_error},
          {"max_abs_error", s.max_abs_error},
          {"evaluated", s.evaluated},
          {"total", s.total},
          {"coverage", s.coverage()}};
}

// The paper's table (pair models): relative error, RMSE, max.
void PairTable(const CompareOutcome& c, std::ostringstream& out) {
  char line[512];
  std::snprintf(line, sizeof(line), "%-10s %12s %10s %10s", "method",
                "avg rel err", "RMSE", "max err");
  out << line;
  if (c.folds >= 2) {
    std::snprintf(line, sizeof(line), "   | %12s %10s %10s %9s", "held-out avg",
                  "RMSE", "max err", "coverage");
    out << line;
  }
  out << "\n";
  for (const MethodRow& r : c.methods) {
    if (!r.ok) {
      out << r.label << ": failed: " << r.message << "\n";
      continue;
    }
    std::snprintf(line, sizeof(line), "%-10s %12s %10s %10s", r.label.c_str(),
                  Percent(r.train.avg_rel_error).c_str(),
                  FormatSignificant(r.train.rmse, 4).c_str(),
                  FormatSignificant(r.train.max_abs_error, 4).c_str());
    out << line;
    if (c.folds >= 2) {
      std::snprintf(line, sizeof(line), "   | %12s %10s %10s %9s",
                    Percent(r.heldout.avg_rel_error).c_str(),
                    FormatSignificant(r.heldout.rmse, 4).c_str(),
                    FormatSignificant(r.heldout.max_abs_error, 4).c_str(),
                    Percent(r.heldout.coverage()).c_str());
      out << line;
    }
    if (r.failed_folds > 0) {
      out << "   (" << r.failed_folds << " fold(s) could not be fitted)";
    }
    if (r.train.coverage() < 1.0) {
      out << "   (train coverage " << Percent(r.train.coverage()) << ")";
    }
    out << "\n";
  }
}

// Absolute errors (event models): RMS, mean, 95th percentile, max.
void AbsoluteTable(const CompareOutcome& c, bool truth,
                   std::ostringstream& out) {
  char line[512];
  std::snprintf(line, sizeof(line), "%-10s %10s %10s %10s %10s", "method",
                "RMS", "mean |e|", "p95 |e|", "max |e|");
  out << line;
  if (c.folds >= 2) {
    std::snprintf(line, sizeof(line), "   | %10s %10s %10s %10s %9s",
                  "held-out", "mean |e|", "p95 |e|", "max |e|", "coverage");
    out << line;
  }
  out << "\n";
  for (const MethodRow& r : c.methods) {
    if (!r.ok) {
      out << r.label << ": failed: " << r.message << "\n";
      continue;
    }
    const ErrorSummary& train = truth ? r.truth_train : r.train;
    const ErrorSummary& held = truth ? r.truth_heldout : r.heldout;
    std::snprintf(line, sizeof(line), "%-10s %10s %10s %10s %10s",
                  r.label.c_str(), FormatSignificant(train.rmse, 4).c_str(),
                  FormatSignificant(train.mean_abs_error, 4).c_str(),
                  FormatSignificant(train.p95_abs_error, 4).c_str(),
                  FormatSignificant(train.max_abs_error, 4).c_str());
    out << line;
    if (c.folds >= 2) {
      std::snprintf(line, sizeof(line), "   | %10s %10s %10s %10s %9s",
                    FormatSignificant(held.rmse, 4).c_str(),
                    FormatSignificant(held.mean_abs_error, 4).c_str(),
                    FormatSignificant(held.p95_abs_error, 4).c_str(),
                    FormatSignificant(held.max_abs_error, 4).c_str(),
                    Percent(held.coverage()).c_str());
      out << line;
    }
    if (r.failed_folds > 0) {
      out << "   (" << r.failed_folds << " fold(s) could not be fitted)";
    }
    if (train.coverage() < 1.0) {
      out << "   (train coverage " << Percent(train.coverage()) << ")";
    }
    out << "\n";
  }
}

}  // namespace

Result<CompareOutcome> Compare(const Registry& registry,
                               const CompareRequest& request) {
  const std::string& model_name =
      request.model.empty() ? registry.default_model() : request.model;
  Result<ModelInstance> model =
      CreateModel(registry, model_name, request.model_options);
  if (!model.ok()) return model.status();
  if (request.folds == 1 || request.folds < 0) {
    return InvalidArgument(
        "the number of folds must be 0 (no held-out evaluation) or at least "
        "2");
  }
  std::vector<Method> methods = request.methods;
  if (methods.empty()) {
    for (Method m : {Method::kNone, Method::kUniform, Method::kIterative,
                     Method::kMean, Method::kReference, Method::kJoint}) {
      if (CheckMethod(*model->plugin, m).ok()) methods.push_back(m);
    }
  }
  for (Method m : methods) {
    if (Status s = CheckMethod(*model->plugin, m); !s.ok()) return s;
  }
  if (Status s = request.calibration.Validate(); !s.ok()) return s;
  CompareOutcome out;
  // An in-memory input (memory_input.h) by its name.
  out.input = IsMemoryInputPath(request.input) ? MemoryInputName(request.input)
                                               : request.input;
  out.model = model->name();
  out.kind = model->kind();
  out.aggregate = request.aggregate;
  out.folds = request.folds;
  out.blocked = request.blocked;
  out.seed = request.seed;
  out.loss = request.calibration.loss;
  out.gauge = request.calibration.gauge;
  out.unit = model->calibrated_unit();
  out.device_kind = model->roles().front();
  DatasetOptions read;
  read.progress = request.progress;
  read.require_truth = model->kind() == ObservationKind::kPairs;
  read.where = request.where;
  Result<Dataset> data = ReadDataset(*model, request.input, read);
  if (!data.ok()) return data.status();
  out.input_rows = data->size();
  CalibrationOptions calibration = request.calibration;
  if (Status s = AddConstraints(request.constraints, *model, data->devices(),
                                &calibration);
      !s.ok()) {
    return s;
  }
  out.devices = data->devices().size();
  // The plugin's fold rule (the registry checked it fits the kind).
  if (model->plugin->split == SplitRule::kDirectedPair) {
    if (request.blocked) {
      return InvalidArgument(
          "blocked folds are for event models (events have an order); pair "
          "models fold over directed pairs");
    }
    if (request.aggregate != Aggregation::kNone) {
      data->pairs =
          AggregateRepeatedObservations(data->pairs, request.aggregate)
              .observations;
    }
    out.observations = data->pairs.size();
    out.model_options = model->model_options();
    ComparisonOptions copt;
    copt.methods = methods;
    copt.calibration = calibration;
    copt.folds = request.folds;
    copt.seed = request.seed;
    for (const std::string& file : request.positions) {
      Result<KnownPositions> known = ReadPositions(file);
      if (!known.ok()) return known.status();
      copt.positions.push_back(std::move(known).value());
    }
    Result<std::vector<MethodComparison>> rows =
        CompareMethods(*model->pair, data->pairs, copt);
    if (!rows.ok()) return rows.status();
    out.error = "calibrated value minus truth";
    for (const MethodComparison& r : *rows) {
      MethodRow row;
      row.method = r.method;
      row.label = r.label;
      row.ok = r.ok;
      row.message = r.message;
      row.train = r.train;
      row.heldout = r.heldout;
      row.failed_folds = r.failed_folds;
      out.methods.push_back(std::move(row));
    }
    return out;
  }
  if (!request.positions.empty()) {
    return InvalidArgument("--positions is for pair models; model '" +
                           model_name + "' reads events");
  }
  if (request.aggregate != Aggregation::kNone) {
    return InvalidArgument(
        "aggregating repeated measurements is for pair models; model '" +
        model_name + "' reads events");
  }
  Result<nlohmann::json> filled = model->event->OptionsFromData(data->events);
  if (!filled.ok()) return filled.status();
  Result<ModelInstance> complete = CreateModel(registry, model_name, *filled);
  if (!complete.ok()) return complete.status();
  out.model_options = complete->model_options();
  out.observations = data->size();
  out.events = data->events.num_events();
  EventComparisonOptions eopt;
  eopt.methods = methods;
  eopt.calibration = calibration;
  eopt.folds = request.folds;
  eopt.blocked = request.blocked;
  eopt.seed = request.seed;
  Result<std::vector<EventMethodComparison>> rows =
      CompareEventMethods(*complete->event, data->events, eopt);
  if (!rows.ok()) return rows.status();
  out.error = "difference of the calibrated readings of two " +
              out.device_kind + "s in one event";
  for (const EventMethodComparison& r : *rows) {
    MethodRow row;
    row.method = r.method;
    row.label = ToString(r.method);
    row.ok = r.ok;
    row.message = r.message;
    row.train = r.train;
    row.heldout = r.heldout;
    row.has_truth = data->events.has_truth();
    row.truth_train = r.truth_train;
    row.truth_heldout = r.truth_heldout;
    row.failed_folds = r.failed_folds;
    out.methods.push_back(std::move(row));
  }
  return out;
}

std::string CompareText(const CompareOutcome& c) {
  std::ostringstream out;
  const bool pairs = c.kind == ObservationKind::kPairs;
  if (pairs) {
    out << c.input << ": " << c.observations << " observations";
    if (c.aggregate != Aggregation::kNone) {
      out << " (" << ToString(c.aggregate) << " of each pair's repeats, "
          << c.input_rows << " rows)";
    }
    out << ", " << c.devices << " devices, model " << c.model << " (" << c.unit
        << ")\n";
    out << "error of the calibrated distance against the truth; train = "
           "fitted and evaluated on all data (the paper's protocol)";
    if (c.folds >= 2) {
      out << ", held-out = " << c.folds
          << "-fold over transmitter-receiver pairs (seed " << c.seed << ")";
    }
    out << "\n\n";
    PairTable(c, out);
    out << "\nRMSE and max err in " << c.unit << ".\n";
    return out.str();
  }
  out << c.input << ": " << c.observations << " readings of " << c.events
      << " events, " << c.devices << " " << c.device_kind << "s, model "
      << c.model << " (" << c.unit << ")\n";
  out << "error: " << c.error << "; train = fitted and evaluated on all events";
  if (c.folds >= 2) {
    out << ", held-out = " << c.folds << "-fold over events ("
        << (c.blocked ? "contiguous blocks in order"
                      : "seed " + std::to_string(c.seed))
        << ")";
  }
  out << "\n\n";
  AbsoluteTable(c, /*truth=*/false, out);
  const bool truth = !c.methods.empty() && c.methods.front().has_truth;
  if (truth) {
    out << "\nagainst the truth, after one map of the calibrated scale onto "
           "the true one per connected component (the gauge):\n";
    AbsoluteTable(c, /*truth=*/true, out);
  }
  out << "\nerrors in " << c.unit << ".\n";
  return out.str();
}

nlohmann::ordered_json CompareJson(const CompareOutcome& c) {
  nlohmann::ordered_json methods = nlohmann::ordered_json::object();
  for (const MethodRow& r : c.methods) {
    nlohmann::ordered_json m;
    if (!r.ok) {
      m["error"] = r.message;
    } else {
      m["train"] = SummaryJson(r.train);
      if (c.folds >= 2) {
        m["heldout"] = SummaryJson(r.heldout);
        m["failed_folds"] = r.failed_folds;
      }
      if (r.has_truth) {
        m["truth_train"] = SummaryJson(r.truth_train);
        if (c.folds >= 2) m["truth_heldout"] = SummaryJson(r.truth_heldout);
      }
    }
    methods[r.label] = std::move(m);
  }
  return {{"macrocal_version", MacrocalVersion()},
          {"input", c.input},
          {"model", {{"name", c.model}, {"options", c.model_options}}},
          {"kind", ToString(c.kind)},
          {"observations", c.observations},
          {"input_rows", c.input_rows},
          {"aggregate", ToString(c.aggregate)},
          {"devices", c.devices},
          {"events", c.events},
          {"folds", c.folds},
          {"blocked", c.blocked},
          {"seed", c.seed},
          {"loss", ToString(c.loss)},
          {"gauge", ToString(c.gauge)},
          {"unit", c.unit},
          {"error", c.error},
          {"methods", std::move(methods)}};
}

}  // namespace macrocal
