// Writing the parameter file (macrocal/parameter_file.h): the JSON document,
// whole or one device at a time, and the long CSV form.
#include <cmath>
#include <limits>
#include <sstream>
#include <string>
#include <utility>

#include "macrocal/csv_table.h"
#include "macrocal/device_registry.h"
#include "macrocal/number_format.h"
#include "macrocal/observation_graph.h"
#include "macrocal/parameter_file.h"
#include "macrocal/version.h"
#include "parameter_file_format.h"

namespace macrocal {
namespace {

using parameter_file_internal::kFormat;
using parameter_file_internal::kVersion;

// One device's object of the "devices" array.
nlohmann::json DeviceJson(const ParameterReport& report, int32_t d) {
  using nlohmann::json;
  const auto& specs = *report.parameters;
  const auto& roles = report.roles;
  const CalibrationResult& result = *report.result;
  const ParameterUncertainty& u = result.uncertainty;
  const DeviceRegistry& registry = *report.devices;
  json p = json::object();
  for (size_t s = 0; s < specs.size(); ++s) {
    const int slot = static_cast<int>(s);
    const ParameterStatus st = result.values.status(d, slot);
    json v = st == ParameterStatus::kUnidentified
                 ? json(nullptr)
                 : json(result.values.value(d, slot));
    p[specs[s].name] = {{"value", std::move(v)},
                        {"unit", specs[s].unit},
                        {"status", ToString(st)}};
    if (u.available) {
      const double sigma = u.Sigma(d, slot);
      p[specs[s].name]["sigma"] =
          std::isnan(sigma) ? json(nullptr) : json(sigma);
    }
  }
  json counts = json::object();
  for (size_t r = 0; r < roles.size(); ++r) {
    counts[roles[r]] = report.observations[r][static_cast<size_t>(d)];
  }
  json device = {{"id", registry.name(d)},
                 {"component", report.component[static_cast<size_t>(d)]},
                 {"observations", std::move(counts)},
                 {"parameters", std::move(p)}};
  if (!report.derived.quantities.empty()) {
    // Model::Derived: value (rounded for a register), unrounded, σ, unit.
    json derived = json::object();
    for (const DerivedQuantity& q : report.derived.quantities) {
      const double x = q.value[static_cast<size_t>(d)];
      const double s = q.sigma[static_cast<size_t>(d)];
      json v = {{"unit", q.unit}};
      if (!q.Writable(x)) {
        v["value"] = nullptr;
      } else if (q.integer) {
        v["value"] = static_cast<int64_t>(std::llround(x));
        v["unrounded"] = x;
      } else {
        v["value"] = x;
      }
      v["sigma"] = std::isfinite(s) ? json(s) : json(nullptr);
      derived[q.name] = std::move(v);
    }
    device["derived"] = std::move(derived);
  }
  if (u.available) {
    // Correlation matrix of the device's parameters (declaration order),
    // null where a parameter has no σ > 0.
    json rows = json::array();
    for (size_t a = 0; a < specs.size(); ++a) {
      json row = json::array();
      for (size_t b = 0; b < specs.size(); ++b) {
        const double r =
            u.Correlation(d, static_cast<int>(a), static_cast<int>(b));
        row.push_back(std::isnan(r) ? json(nullptr) : json(r));
      }
      rows.push_back(std::move(row));
    }
    device["correlation"] = std::move(rows);
  }
  return device;
}

// Everything but "devices" (which ParametersToJson and ParametersToJsonText
// add, whole or one device at a time).
nlohmann::json ParametersHeadJson(const ParameterReport& report) {
  using nlohmann::json;
  const auto& specs = *report.parameters;
  const auto& roles = report.roles;
  const CalibrationResult& result = *report.result;
  json j;
  j["format"] = kFormat;
  j["version"] = kVersion;
  j["program"] = std::string("macrocal ") + MacrocalVersion();
  j["macrocal_version"] = MacrocalVersion();
  j["model"] = {{"name", report.model_name},
                {"options", report.model_options},
                {"observations", report.observation_kind}};
  j["method"] = ToString(result.method);
  json components = json::array();
  for (const ComponentGauge& g : result.gauge) {
    json c = {{"component", g.component},
              {"devices", g.num_devices},
              {"directions", g.directions}};
    if (!g.reference.empty()) c["reference"] = g.reference;
    if (!g.pinned.empty()) c["pinned"] = g.pinned;
    if (!g.determined.empty()) c["determined"] = g.determined;
    c["unknowns"] = g.unknowns;
    c["rank"] = g.rank;
    c["held"] = g.held;
    c["unidentified"] = g.unidentified;
    components.push_back(std::move(c));
  }
  j["gauge"] = {{"policy", ToString(result.gauge_policy)},
                {"components", std::move(components)}};
  // Weak corners (calibration.h, UnidentifiedPart); only when there are any,
  // so files of fits without them stay as they were.
  if (!result.unidentified_parts.empty()) {
    json parts = json::array();
    for (const UnidentifiedPart& p : result.unidentified_parts) {
      parts.push_back({{"component", p.component},
                       {"devices", p.devices},
                       {"parameters", p.parameters},
                       {"invisible_directions", p.invisible_directions},
                       {"directions", p.directions},
                       {"observations", p.observations},
                       {"unknowns", p.unknowns}});
    }
    j["gauge"]["unidentified_parts"] = std::move(parts);
  }
  // Implausible values (plausibility.h); only when there are any.
  if (!result.implausible.empty()) {
    json entries = json::array();
    for (const ImplausibleValues& e : result.implausible) {
      entries.push_back({{"kind", e.kind},
                         {"parameter", e.parameter},
                         {"range", e.range},
                         {"count", e.count},
                         {"estimated", e.estimated},
                         {"devices", e.devices},
                         {"values", e.worst},
                         {"prior", "*:" + e.parameter + "=MEAN,SIGMA"},
                         {"default", e.suggested_mean}});
    }
    j["implausible"] = std::move(entries);
  }
  json parameters = json::array();
  for (const auto& s : specs) {
    parameters.push_back({{"name", s.name},
                          {"unit", s.unit},
                          {"default", s.default_value},
                          {"role", roles[static_cast<size_t>(s.role)]},
                          {"description", s.description}});
  }
  j["parameters"] = std::move(parameters);
  const ParameterUncertainty& u = result.uncertainty;
  const FitStatistics& st = result.statistics;
  j["fit"] = {{"observations", st.observations},
              {"unknowns", st.unknowns},
              {"gauge_constraints", st.gauge_constraints},
              {"priors", st.priors},
              {"degrees_of_freedom", st.degrees_of_freedom},
              {"weighted_rss", st.weighted_rss},
              {"rms_residual", st.rms_residual},
              {"chi2", st.chi2},
              {"reduced_chi2", st.reduced_chi2},
              {"loss", ToString(result.loss)},
              {"irls_iterations", st.irls_iterations},
              {"robust_scale", st.robust_scale},
              {"downweighted", st.downweighted},
              {"residual_unit", report.residual_unit},
              {"termination", ToString(st.termination)},
              {"backend", st.backend},
              {"factor_nonzeros", st.factor_nonzeros},
              {"solver_reason", st.backend_reason},
              {"solver_iterations", st.solver_iterations},
              {"relative_gradient", st.relative_gradient},
              {"stages", result.stages},
              {"notes", result.notes}};
  if (u.available) {
    j["fit"]["uncertainty"] = {{"scale", u.scale}};
  } else if (!u.skipped_because.empty()) {
    j["fit"]["uncertainty"] = {{"skipped_because", u.skipped_because}};
  }
  if (report.nonlinear) {
    j["fit"]["nonlinear_iterations"] = st.nonlinear_iterations;
    j["fit"]["step_halvings"] = st.step_halvings;
    j["fit"]["nonlinear_converged"] = st.nonlinear_converged;
  }
  for (const auto& [key, value] : report.extra_fit.items()) {
    j["fit"][key] = value;
  }
  if (!report.derived.quantities.empty()) {
    // What the devices' "derived" values are (Model::Derived).
    json quantities = json::array();
    for (const DerivedQuantity& q : report.derived.quantities) {
      quantities.push_back({{"name", q.name},
                            {"unit", q.unit},
                            {"description", q.description},
                            {"integer", q.integer}});
    }
    j["quantities"] = {{"derived", std::move(quantities)},
                       {"notes", report.derived.notes}};
  }
  return j;
}

}  // namespace

nlohmann::json ParametersToJson(const ParameterReport& report) {
  using nlohmann::json;
  json j = ParametersHeadJson(report);
  const DeviceRegistry& registry = *report.devices;
  json devices = json::array();
  for (int32_t d = 0; d < registry.size(); ++d) {
    devices.push_back(DeviceJson(report, d));
  }
  j["devices"] = std::move(devices);
  return j;
}

std::string ParametersToJsonText(const ParameterReport& report,
                                 const nlohmann::json& extra) {
  using nlohmann::json;
  constexpr auto kReplace = json::error_handler_t::replace;
  json head = ParametersHeadJson(report);
  for (const auto& [key, value] : extra.items()) head[key] = value;
  // An extra key that sorts before "devices" (or replaces it) would break
  // the splice below: such a document is dumped whole.
  if (!extra.is_object() ||
      (!head.empty() && head.begin().key() <= "devices")) {
    json whole = ParametersToJson(report);
    for (const auto& [key, value] : extra.items()) whole[key] = value;
    return whole.dump(2, ' ', false, kReplace) + "\n";
  }
  // "devices" is the first key of the (sorted) object: the array is written
  // device by device at its nesting depth (each line of an element indented
  // by four spaces), then the rest of the object follows.
  std::string out = "{\n  \"devices\": ";
  const DeviceRegistry& registry = *report.devices;
  if (registry.size() == 0) {
    out += "[]";
  } else {
    out += "[\n";
    for (int32_t d = 0; d < registry.size(); ++d) {
      const std::string text =
          DeviceJson(report, d).dump(2, ' ', false, kReplace);
      out += "    ";
      for (char c : text) {
        out += c;
        if (c == '\n') out += "    ";
      }
      out += d + 1 < registry.size() ? ",\n" : "\n";
    }
    out += "  ]";
  }
  const std::string rest = head.dump(2, ' ', false, kReplace);
  // rest is "{\n  \"excluded\": …\n}": its members follow the array.
  out += ",\n";
  out.append(rest, 2, std::string::npos);
  out += "\n";
  return out;
}

std::string ParametersToCsv(const ParameterReport& report) {
  std::ostringstream out;
  const CalibrationResult& result = *report.result;
  const ParameterUncertainty& u = result.uncertainty;
  out << "device,parameter,value,unit,status" << (u.available ? ",sigma" : "")
      << "\n";
  const auto& specs = *report.parameters;
  const DeviceRegistry& devices = *report.devices;
  for (int32_t d = 0; d < devices.size(); ++d) {
    for (size_t s = 0; s < specs.size(); ++s) {
      const int slot = static_cast<int>(s);
      const ParameterStatus st = result.values.status(d, slot);
      out << CsvEscape(devices.name(d)) << ',' << specs[s].name << ',';
      if (st != ParameterStatus::kUnidentified) {
        out << FormatShortest(result.values.value(d, slot));
      }
      out << ',' << CsvEscape(specs[s].unit) << ',' << ToString(st);
      if (u.available) {
        out << ',';
        if (!std::isnan(u.Sigma(d, slot)))
          out << FormatShortest(u.Sigma(d, slot));
      }
      out << '\n';
    }
    // Derived quantities (Model::Derived) as rows of status "derived".
    for (const DerivedQuantity& q : report.derived.quantities) {
      const double x = q.value[static_cast<size_t>(d)];
      const double s = q.sigma[static_cast<size_t>(d)];
      out << CsvEscape(devices.name(d)) << ',' << CsvEscape(q.name) << ',';
      if (q.Writable(x)) {
        out << (q.integer ? std::to_string(std::llround(x))
                          : FormatShortest(x));
      }
      out << ',' << CsvEscape(q.unit) << ",derived";
      if (u.available) {
        out << ',';
        if (std::isfinite(s)) out << FormatShortest(s);
      }
      out << '\n';
    }
  }
  return out.str();
}

SlotCovariance DerivedCovariance(const ParameterUncertainty& u) {
  return [&u](int32_t device, int a, int b) {
    return u.available ? u.Covariance(device, a, b)
                       : std::numeric_limits<double>::quiet_NaN();
  };
}

ParameterReport PairParameterReport(const Model& model,
                                    const PairObservations& obs,
                                    const CalibrationResult& result) {
  ParameterReport r;
  r.model_name = model.name();
  r.model_options = model.options();
  r.observation_kind = "pairs";
  r.parameters = &model.parameters();
  r.roles = model.roles();
  r.devices = &obs.devices;
  const ObservationGraph graph(obs);
  r.component = graph.component();
  r.observations.assign(2, std::vector<int64_t>(obs.devices.size()));
  for (int32_t d = 0; d < obs.devices.size(); ++d) {
    r.observations[0][d] = graph.degree(d, 0);
    r.observations[1][d] = graph.degree(d, 1);
  }
  r.result = &result;
  r.residual_unit = model.residual_unit();
  r.nonlinear = model.nonlinear();
  r.derived = model.Derived(obs.devices, result.values,
                            DerivedCovariance(result.uncertainty));
  return r;
}

nlohmann::json ParametersToJson(const Model& model, const PairObservations& obs,
                                const CalibrationResult& result) {
  return ParametersToJson(PairParameterReport(model, obs, result));
}

std::string ParametersToCsv(const Model& model, const PairObservations& obs,
                            const CalibrationResult& result) {
  return ParametersToCsv(PairParameterReport(model, obs, result));
}

}  // namespace macrocal
