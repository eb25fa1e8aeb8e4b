// The extension module of the Python package (apps/python/macrocal): the
// library's request layer (fit_request.h, apply_request.h, ...) over the
// built-in registry, as the command line uses it. Requests come in as JSON
// text (the package builds them from keyword arguments), results go out as
// dicts of the library's own texts (parameter file, reports, CSV), which
// the package turns into DataFrames. A failure is returned as
// {"error": {"code", "message", "devices"}}, never thrown: the package
// raises macrocal.Error or macrocal.InputError with the message as is.
// Observations held in memory go through MemoryInput (memory_input.h), so
// every reader validates them as it does files.
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "builtin/builtin_plugins.h"
#include "macrocal/apply_request.h"
#include "macrocal/atomic_file.h"
#include "macrocal/compare_request.h"
#include "macrocal/fault_injection.h"
#include "macrocal/faults.h"
#include "macrocal/fit_report.h"
#include "macrocal/fit_request.h"
#include "macrocal/memory_input.h"
#include "macrocal/model_instance.h"
#include "macrocal/positions.h"
#include "macrocal/registry.h"
#include "macrocal/row_filter.h"
#include "macrocal/simulate_request.h"

namespace py = pybind11;

namespace macrocal::python {
namespace {

using Json = nlohmann::json;

const char* CodeName(StatusCode code) {
  switch (code) {
    case StatusCode::kOk:
      return "ok";
    case StatusCode::kInvalidInput:
      return "invalid_input";
    case StatusCode::kInvalidArgument:
      return "invalid_argument";
    case StatusCode::kNotFound:
      return "not_found";
    case StatusCode::kUnidentifiable:
      return "unidentifiable";
    case StatusCode::kNumerical:
      return "numerical";
    case StatusCode::kIoError:
      return "io_error";
  }
  return "unknown";
}

py::dict ErrorDict(const Status& status) {
  py::dict error;
  error["code"] = CodeName(status.code());
  error["message"] = status.message();
  error["devices"] = status.devices();
  py::dict out;
  out["error"] = error;
  return out;
}

// A request field, or `fallback` when absent or null.
template <typename T>
T Get(const Json& request, const char* key, T fallback) {
  auto it = request.find(key);
  if (it == request.end() || it->is_null()) return fallback;
  return it->get<T>();
}

// The fields that fit, compare and faults share: calibration options and
// constraints, as the command line's flags set them.
Status ReadCalibration(const Json& r, CalibrationOptions* c,
                       ConstraintSources* sources) {
  if (Result<GaugePolicy> g =
          ParseGaugePolicy(Get<std::string>(r, "gauge", "sum-to-zero"));
      g.ok()) {
    c->gauge = *g;
  } else {
    return g.status();
  }
  c->reference = Get<std::string>(r, "reference", "");
  c->reference_receiver = Get<std::string>(r, "reference_receiver", "");
  if (Result<Loss> loss = ParseLoss(Get<std::string>(r, "loss", "squared"));
      loss.ok()) {
    c->loss = *loss;
  } else {
    return loss.status();
  }
  c->loss_tuning = Get<double>(r, "loss_tuning", 0.0);
  c->strict = Get<bool>(r, "strict", false);
  if (Result<UncertaintyMode> mode =
          ParseUncertaintyMode(Get<std::string>(r, "uncertainty", "auto"));
      mode.ok()) {
    c->uncertainty = *mode;
  } else {
    return mode.status();
  }
  if (Result<LinearSolver> solver =
          ParseLinearSolver(Get<std::string>(r, "solver", "auto"));
      solver.ok()) {
    c->solver = *solver;
  } else {
    return solver.status();
  }
  c->solver_tolerance = Get<double>(r, "solver_tolerance", 1e-10);
  c->weights_are_inverse_variances = Get<bool>(r, "sigma_from_weights", false);
  sources->hold_specs =
      Get<std::vector<std::string>>(r, "hold", std::vector<std::string>{});
  sources->hold_file = Get<std::string>(r, "hold_file", "");
  sources->prior_specs =
      Get<std::vector<std::string>>(r, "prior", std::vector<std::string>{});
  sources->prior_file = Get<std::string>(r, "prior_file", "");
  sources->anchors = Get<std::string>(r, "anchors", "");
  return Status::Ok();
}

// The request's "where": a list of "COLUMN=VALUE" (as `--where`).
Result<std::vector<RowCondition>> ReadWhere(const Json& r) {
  std::vector<RowCondition> out;
  for (const std::string& spec :
       Get<std::vector<std::string>>(r, "where", std::vector<std::string>{})) {
    Result<RowCondition> c = ParseRowCondition(spec);
    if (!c.ok()) return c.status();
    out.push_back(std::move(c).value());
  }
  return out;
}

FaultOptions ReadFaultOptions(const Json& r) {
  FaultOptions options;
  options.alpha = Get<double>(r, "alpha", options.alpha);
  options.max_rounds = Get<int>(r, "max_rounds", options.max_rounds);
  return options;
}

// The model's options checked against the registry (errors as the command
// line's: "model 'tof': ..."); `complete`: with the defaults filled in.
Result<Json> ModelOptions(const Registry& registry, const Json& r,
                          std::string* model, bool complete = true) {
  *model = Get<std::string>(r, "model", "");
  const std::string name = model->empty() ? registry.default_model() : *model;
  Result<const ModelPlugin*> plugin = registry.Model(name);
  if (!plugin.ok()) return plugin.status();
  const Json given = Get<Json>(r, "model_options", Json::object());
  Result<Json> checked =
      CheckOptions((*plugin)->options, given, "model '" + name + "'");
  if (!checked.ok() || complete) return checked;
  return given;
}

// A request's JSON text; an error names what is wrong with it.
Result<Json> ParseRequest(const std::string& text) {
  Json r = Json::parse(text, nullptr, false);
  if (r.is_discarded() || !r.is_object()) {
    return InvalidArgument("python: the request is not a JSON object");
  }
  return r;
}

py::dict FitCall(const std::string& text) {
  Result<Json> parsed = ParseRequest(text);
  if (!parsed.ok()) return ErrorDict(parsed.status());
  const Json& r = *parsed;
  const Registry& registry = BuiltinRegistry();
  FitRequest request;
  std::string text_out, json_out, csv_out, faults_json, excluded_summary;
  std::optional<std::string> residuals, positions;
  std::vector<std::string> notes, stages;
  std::string model, method, residual_unit;
  Status status;
  try {
    py::gil_scoped_release release;
    status = [&]() -> Status {
      Result<Json> options = ModelOptions(registry, r, &request.model);
      if (!options.ok()) return options.status();
      request.model_options = *options;
      request.input = Get<std::string>(r, "input", "");
      const std::string method_name = Get<std::string>(r, "method", "");
      if (!method_name.empty()) {
        Result<Method> m = ParseMethod(method_name);
        if (!m.ok()) return m.status();
        request.calibration.method = *m;
        request.method_given = true;
      }
      if (Status s =
              ReadCalibration(r, &request.calibration, &request.constraints);
          !s.ok()) {
        return s;
      }
      Result<Aggregation> aggregation =
          ParseAggregation(Get<std::string>(r, "aggregate", "none"));
      if (!aggregation.ok()) return aggregation.status();
      request.aggregate = *aggregation;
      if (Get<bool>(r, "exclude_faults", false)) {
        request.exclude_faults = ReadFaultOptions(r);
      }
      request.positions = Get<std::string>(r, "positions", "");
      Result<std::vector<RowCondition>> where = ReadWhere(r);
      if (!where.ok()) return where.status();
      request.where = std::move(where).value();
      request.keep_input_rows = *aggregation == Aggregation::kNone;
      Result<FitOutcome> fit = Fit(registry, request);
      if (!fit.ok()) return fit.status();
      text_out = FitReportText(*fit);
      json_out = FitParametersJsonText(*fit);
      csv_out = FitParametersCsv(*fit);
      if (!fit->aggregated) {
        Result<std::string> rows = FitResidualsCsv(*fit);
        if (!rows.ok()) return rows.status();
        residuals = std::move(rows).value();
      }
      if (fit->positions) {
        positions = PositionsCsv(*fit->positions, fit->data.devices());
      }
      if (fit->faults) {
        faults_json = FaultReportJson(*fit->faults);
        excluded_summary = ExcludedFaultsSummary(*fit->faults);
      }
      notes = fit->result.notes;
      stages = fit->result.stages;
      model = fit->model.name();
      method = ToString(fit->result.method);
      residual_unit = fit->model.residual_unit();
      return Status::Ok();
    }();
  } catch (const std::exception& e) {
    // nlohmann::json type errors in the request (a list where a text
    // belongs): the package builds requests, so this is a bad argument.
    status = InvalidArgument(std::string("python: bad request: ") + e.what());
  }
  if (!status.ok()) return ErrorDict(status);
  py::dict out;
  out["text"] = text_out;
  out["parameters_json"] = json_out;
  out["parameters_csv"] = csv_out;
  out["residuals_csv"] =
      residuals ? py::object(py::str(*residuals)) : py::object(py::none());
  out["positions_csv"] =
      positions ? py::object(py::str(*positions)) : py::object(py::none());
  out["faults_json"] = faults_json.empty() ? py::object(py::none())
                                           : py::object(py::str(faults_json));
  out["excluded_summary"] = excluded_summary;
  out["notes"] = notes;
  out["stages"] = stages;
  out["model"] = model;
  out["method"] = method;
  out["residual_unit"] = residual_unit;
  return out;
}

py::dict ApplyCall(const std::string& params, const std::string& input,
                   const std::string& column,
                   const std::vector<std::string>& where) {
  ApplyRequest request;
  request.params = params;
  request.input = input;
  request.column = column;
  for (const std::string& spec : where) {
    Result<RowCondition> c = ParseRowCondition(spec);
    if (!c.ok()) return ErrorDict(c.status());
    request.where.push_back(std::move(c).value());
  }
  std::optional<Result<ApplyOutcome>> applied;
  try {
    py::gil_scoped_release release;
    applied.emplace(Apply(BuiltinRegistry(), request));
  } catch (const std::exception& e) {  // out of memory
    return ErrorDict(
        InvalidArgument(std::string("python: apply: ") + e.what()));
  }
  if (!applied->ok()) return ErrorDict(applied->status());
  py::dict out;
  out["csv"] = (*applied)->csv;
  out["rows"] = (*applied)->rows;
  out["uncalibrated"] = (*applied)->uncalibrated;
  out["warnings"] = (*applied)->warnings;
  return out;
}

py::dict CompareCall(const std::string& text) {
  Result<Json> parsed = ParseRequest(text);
  if (!parsed.ok()) return ErrorDict(parsed.status());
  const Json& r = *parsed;
  CompareRequest request;
  std::string json_out, text_out;
  Status status;
  try {
    py::gil_scoped_release release;
    status = [&]() -> Status {
      const Registry& registry = BuiltinRegistry();
      Result<Json> options = ModelOptions(registry, r, &request.model);
      if (!options.ok()) return options.status();
      request.model_options = *options;
      request.input = Get<std::string>(r, "input", "");
      for (const std::string& name : Get<std::vector<std::string>>(
               r, "methods", std::vector<std::string>{})) {
        Result<Method> m = ParseMethod(name);
        if (!m.ok()) return m.status();
        request.methods.push_back(*m);
      }
      request.positions = Get<std::vector<std::string>>(
          r, "positions", std::vector<std::string>{});
      if (Status s =
              ReadCalibration(r, &request.calibration, &request.constraints);
          !s.ok()) {
        return s;
      }
      request.folds = Get<int>(r, "folds", 5);
      request.blocked = Get<bool>(r, "blocked", false);
      request.seed = Get<uint64_t>(r, "seed", 1);
      Result<Aggregation> aggregation =
          ParseAggregation(Get<std::string>(r, "aggregate", "none"));
      if (!aggregation.ok()) return aggregation.status();
      request.aggregate = *aggregation;
      Result<std::vector<RowCondition>> where = ReadWhere(r);
      if (!where.ok()) return where.status();
      request.where = std::move(where).value();
      Result<CompareOutcome> compared = Compare(registry, request);
      if (!compared.ok()) return compared.status();
      // As `macrocal compare --format json` writes it.
      json_out =
          CompareJson(*compared).dump(
              2, ' ', false, nlohmann::ordered_json::error_handler_t::replace) +
          "\n";
      text_out = CompareText(*compared);
      return Status::Ok();
    }();
  } catch (const std::exception& e) {
    status = InvalidArgument(std::string("python: bad request: ") + e.what());
  }
  if (!status.ok()) return ErrorDict(status);
  py::dict out;
  out["json"] = json_out;
  out["text"] = text_out;
  return out;
}

py::dict FaultsCall(const std::string& text) {
  Result<Json> parsed = ParseRequest(text);
  if (!parsed.ok()) return ErrorDict(parsed.status());
  const Json& r = *parsed;
  std::string json_out, text_out;
  std::vector<uint8_t> excluded;
  std::vector<double> residual, standardised, redundancy;
  std::vector<int64_t> lines;
  Status status;
  try {
    py::gil_scoped_release release;
    status = [&]() -> Status {
      const Registry& registry = BuiltinRegistry();
      const FaultOptions options = ReadFaultOptions(r);
      const std::string params = Get<std::string>(r, "params", "");
      Result<FaultReport> report = Status::Ok();
      if (!params.empty()) {
        // As `faults --params`: only the options given must agree.
        CalibrationTestRequest request;
        std::string model;
        Result<Json> given = ModelOptions(registry, r, &model, false);
        if (!given.ok()) return given.status();
        request.model = model;
        request.model_options = *given;
        request.params = params;
        request.input = Get<std::string>(r, "input", "");
        const std::string sigma = Get<std::string>(r, "sigma", "calibration");
        if (sigma == "calibration") {
          request.sigma = NoiseScaleSource::kCalibration;
        } else if (sigma == "weights") {
          request.sigma = NoiseScaleSource::kWeights;
        } else if (sigma == "data") {
          request.sigma = NoiseScaleSource::kData;
        } else {
          return InvalidArgument(
              "sigma must be calibration, weights or data, not '" + sigma +
              "'");
        }
        Result<std::vector<RowCondition>> where = ReadWhere(r);
        if (!where.ok()) return where.status();
        request.where = std::move(where).value();
        report = TestAgainstCalibration(registry, request, options);
      } else {
        FitRequest request;
        Result<Json> model_options = ModelOptions(registry, r, &request.model);
        if (!model_options.ok()) return model_options.status();
        request.model_options = *model_options;
        request.input = Get<std::string>(r, "input", "");
        if (Status s =
                ReadCalibration(r, &request.calibration, &request.constraints);
            !s.ok()) {
          return s;
        }
        Result<std::vector<RowCondition>> where = ReadWhere(r);
        if (!where.ok()) return where.status();
        request.where = std::move(where).value();
        report = DetectFaults(registry, request, options);
      }
      if (!report.ok()) return report.status();
      json_out = FaultReportJson(*report);
      text_out = FaultReportText(*report);
      excluded = report->excluded;
      residual = report->residual;
      standardised = report->standardised_residual;
      redundancy = report->redundancy;
      lines = report->lines;
      return Status::Ok();
    }();
  } catch (const std::exception& e) {
    status = InvalidArgument(std::string("python: bad request: ") + e.what());
  }
  if (!status.ok()) return ErrorDict(status);
  py::dict out;
  out["json"] = json_out;
  out["text"] = text_out;
  std::vector<bool> flags(excluded.begin(), excluded.end());
  out["excluded"] = flags;
  out["residual"] = residual;
  out["standardised_residual"] = standardised;
  out["redundancy"] = redundancy;
  out["lines"] = lines;
  return out;
}

py::dict SimulateCall(const std::string& layout, const std::string& options,
                      const std::string& fault_options) {
  Result<Json> o = ParseRequest(options);
  if (!o.ok()) return ErrorDict(o.status());
  Result<Json> f = ParseRequest(fault_options);
  if (!f.ok()) return ErrorDict(f.status());
  std::optional<Result<Simulated>> sim;
  try {
    py::gil_scoped_release release;
    sim.emplace(
        Simulate(BuiltinRegistry(), layout, *o, f->empty() ? Json() : *f));
  } catch (const std::exception& e) {  // out of memory, a bad option type
    return ErrorDict(
        InvalidArgument(std::string("python: simulate: ") + e.what()));
  }
  if (!sim->ok()) return ErrorDict(sim->status());
  py::dict out;
  out["csv"] = (*sim)->csv;
  // As `simulate --truth-params` writes it.
  out["truth_json"] =
      (*sim)->truth.dump(2, ' ', false, Json::error_handler_t::replace) + "\n";
  out["positions_csv"] = (*sim)->positions_csv;
  out["devices"] = (*sim)->devices;
  out["rows"] = (*sim)->rows;
  return out;
}

Json OptionsJson(const std::vector<OptionSpec>& specs) {
  Json out = Json::array();
  for (const OptionSpec& s : specs) {
    Json o = {{"name", s.name},
              {"type", ToString(s.type)},
              {"default", s.default_value},
              {"help", s.help}};
    if (!s.choices.empty()) o["choices"] = s.choices;
    if (s.from_data) o["from_data"] = true;
    out.push_back(std::move(o));
  }
  return out;
}

// The registry as `macrocal models --format json` lists it (without the
// command-line flag names), plus the fault injection options of simulate.
py::dict ModelsCall() {
  const Registry& registry = BuiltinRegistry();
  Json models = Json::array();
  for (const ModelPlugin* p : registry.models()) {
    Result<ModelInstance> m = CreateModel(registry, p->name, {});
    if (!m.ok()) return ErrorDict(m.status());
    const std::vector<std::string> roles = m->roles();
    Json methods = Json::array();
    for (Method method : p->methods) methods.push_back(ToString(method));
    Json params = Json::array();
    for (const ParameterSpec& s : m->parameters()) {
      params.push_back({{"name", s.name},
                        {"unit", s.unit},
                        {"role", roles[static_cast<size_t>(s.role)]},
                        {"default", s.default_value},
                        {"description", s.description}});
    }
    models.push_back({{"name", p->name},
                      {"kind", ToString(p->kind)},
                      {"summary", p->summary},
                      {"methods", methods},
                      {"parameters", params},
                      {"options", OptionsJson(p->options)}});
  }
  Json layouts = Json::array();
  for (const SimulatorPlugin* s : registry.simulators()) {
    layouts.push_back({{"layout", s->layout},
                       {"model", s->model},
                       {"summary", s->summary},
                       {"options", OptionsJson(s->options)}});
  }
  py::dict out;
  out["json"] = Json{{"models", models},
                     {"layouts", layouts},
                     {"fault_injection", OptionsJson(FaultInjectionOptions())},
                     {"default_model", registry.default_model()}}
                    .dump();
  return out;
}

py::dict WriteAtomically(const std::string& path, const std::string& content) {
  Status s;
  {
    py::gil_scoped_release release;
    s = WriteFileAtomically(path, content);
  }
  if (!s.ok()) return ErrorDict(s);
  return py::dict();
}

}  // namespace
}  // namespace macrocal::python

PYBIND11_MODULE(macrocal_native, m) {
  namespace mp = macrocal::python;
  m.doc() =
      "macrocal's library (request layer) for the Python package; use the "
      "macrocal package, not this module";
  m.attr("__version__") = MACROCAL_VERSION;
  py::class_<macrocal::MemoryInput>(m, "MemoryInput")
      .def(py::init<std::string, std::string>(), py::arg("name"),
           py::arg("text"))
      .def_property_readonly("path", &macrocal::MemoryInput::path)
      .def_property_readonly("name", &macrocal::MemoryInput::name);
  m.def("fit", &mp::FitCall, py::arg("request"));
  m.def("apply", &mp::ApplyCall, py::arg("params"), py::arg("input"),
        py::arg("column"), py::arg("where"));
  m.def("compare", &mp::CompareCall, py::arg("request"));
  m.def("faults", &mp::FaultsCall, py::arg("request"));
  m.def("simulate", &mp::SimulateCall, py::arg("layout"), py::arg("options"),
        py::arg("fault_options"));
  m.def("models", &mp::ModelsCall);
  m.def("write_file_atomically", &mp::WriteAtomically, py::arg("path"),
        py::arg("content"));
}
