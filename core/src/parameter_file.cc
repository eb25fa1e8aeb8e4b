#include "macrocal/parameter_file.h"

#include <cmath>
#include <sstream>
#include <unordered_map>
#include <utility>

#include "macrocal/csv_table.h"
#include "macrocal/device_registry.h"
#include "macrocal/input_file.h"
#include "macrocal/number_format.h"
#include "macrocal/observation_graph.h"

namespace macrocal {
namespace {

constexpr const char* kFormat = "macrocal-parameters";
constexpr int kVersion = 1;

ParameterStatus StatusFromString(const std::string& s, bool* ok) {
  *ok = true;
  for (ParameterStatus st :
       {ParameterStatus::kDefault, ParameterStatus::kEstimated,
        ParameterStatus::kFixed, ParameterStatus::kGaugeFixed,
        ParameterStatus::kHeld, ParameterStatus::kUnidentified,
        ParameterStatus::kAnchored}) {
    if (s == ToString(st)) return st;
  }
  *ok = false;
  return ParameterStatus::kUnidentified;
}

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
  j["program"] = std::string("macrocal ") + MACROCAL_VERSION;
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
  }
  return out.str();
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

namespace {
Result<ParameterFile> ParseParameterJson(std::string_view text,
                                         const std::string& path);
}  // namespace

Result<ParameterFile> ReadParameterFile(const std::string& path) {
  Result<std::string> text = ReadInputFile(path);
  if (!text.ok()) return text.status();
  return ParseParameterFile(*text, InputName(path));
}

Result<ParameterFile> ParseParameterFile(std::string_view text,
                                         const std::string& name) {
  // Any type mismatch nlohmann reports (a string where a number belongs, ...)
  // is bad input, not a crash.
  try {
    return ParseParameterJson(text, name);
  } catch (const nlohmann::json::exception& e) {
    return InvalidInput(name + ": not a valid macrocal parameter file (" +
                        e.what() + ")");
  }
}

namespace {
Result<ParameterFile> ParseParameterJson(std::string_view text,
                                         const std::string& path) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    return InvalidInput(path + ": not valid JSON (" + e.what() + ")");
  }
  auto bad = [&path](const std::string& what) {
    return InvalidInput(path + ": " + what);
  };
  if (!j.is_object() || !j.contains("format") || !j["format"].is_string() ||
      j["format"].get<std::string>() != kFormat) {
    return bad("not a macrocal parameter file (\"format\" is not \"" +
               std::string(kFormat) + "\")");
  }
  if (!j.contains("format") || !j["format"].is_string() ||
      !j.contains("version") || !j["version"].is_number_integer() ||
      j["version"].get<int64_t>() != kVersion) {
    return bad("unsupported version (this program reads version " +
               std::to_string(kVersion) + ")");
  }
  ParameterFile file;
  if (!j.contains("model") || !j["model"].is_object() ||
      !j["model"].contains("name") || !j["model"]["name"].is_string()) {
    return bad("/model/name is missing");
  }
  file.model = j["model"]["name"].get<std::string>();
  file.model_options = j["model"].value("options", nlohmann::json::object());
  if (!j.contains("parameters") || !j["parameters"].is_array()) {
    return bad("/parameters is missing");
  }
  std::vector<std::string> names;
  std::vector<double> defaults;
  std::unordered_map<std::string, size_t> first_parameter;
  for (const auto& p : j["parameters"]) {
    if (!p.is_object() || !p.contains("name") || !p["name"].is_string() ||
        !p.contains("default") || !p["default"].is_number()) {
      return bad("/parameters: every entry needs a name and a default");
    }
    const std::string& name = p["name"].get_ref<const std::string&>();
    // A name twice would give two slots one key in every device's object.
    if (auto [it, fresh] = first_parameter.emplace(name, names.size());
        !fresh) {
      return bad("/parameters/" + std::to_string(names.size()) +
                 "/name: parameter '" + name + "' is listed twice (also " +
                 "/parameters/" + std::to_string(it->second) + ")");
    }
    names.push_back(name);
    defaults.push_back(p["default"].get<double>());
  }
  file.parameter_names = names;
  if (!j.contains("devices") || !j["devices"].is_array()) {
    return bad("/devices is missing");
  }
  const auto& devices = j["devices"];
  file.values = ParameterValues(static_cast<int32_t>(devices.size()), defaults);
  std::unordered_map<std::string, size_t> first_entry;
  for (size_t d = 0; d < devices.size(); ++d) {
    const std::string at = "/devices/" + std::to_string(d);
    const auto& dev = devices[d];
    if (!dev.is_object() || !dev.contains("id") || !dev["id"].is_string() ||
        !dev.contains("parameters") || !dev["parameters"].is_object()) {
      return bad(at + ": needs \"id\" and \"parameters\"");
    }
    const std::string& id = dev["id"].get_ref<const std::string&>();
    // Ids read back as the bytes they were (device_registry.h): JSON can
    // spell what no input table holds ("", "\u0000", "\n").
    if (const char* why = InvalidDeviceId(id)) {
      return bad(at + "/id: device id " + QuotedForMessage(id) + " " + why);
    }
    if (auto [it, fresh] = first_entry.emplace(id, d); !fresh) {
      return bad(at + "/id: device '" + id +
                 "' is listed twice (also /devices/" +
                 std::to_string(it->second) + ")");
    }
    file.devices.push_back(id);
    for (size_t s = 0; s < names.size(); ++s) {
      const std::string pat = at + "/parameters/" + names[s];
      if (!dev["parameters"].contains(names[s]))
        return bad(pat + " is missing");
      const auto& p = dev["parameters"][names[s]];
      if (!p.is_object() || !p.contains("status") || !p["status"].is_string()) {
        return bad(pat + " must be an object with a \"status\" string");
      }
      bool ok = false;
      const ParameterStatus st =
          StatusFromString(p.value("status", std::string()), &ok);
      if (!ok) return bad(pat + "/status is not a known status");
      const int32_t di = static_cast<int32_t>(d);
      const int slot = static_cast<int>(s);
      file.values.set_status(di, slot, st);
      if (st == ParameterStatus::kUnidentified) continue;
      if (!p.contains("value") || !p["value"].is_number() ||
          !std::isfinite(p["value"].get<double>())) {
        return bad(pat + "/value must be a finite number");
      }
      file.values.value(di, slot) = p["value"].get<double>();
    }
  }
  // Fit statistics are optional (older files have no noise_scale); where
  // present, those that `faults --params` reads must be numbers ≥ 0 or
  // null.
  if (j.contains("fit")) {
    if (!j["fit"].is_object()) return bad("/fit must be an object");
    for (auto [key, out] : {std::pair{"noise_scale", &file.noise_scale},
                            std::pair{"reduced_chi2", &file.reduced_chi2},
                            std::pair{"observations", &file.fit_observations},
                            std::pair{"unknowns", &file.fit_unknowns}}) {
      if (!j["fit"].contains(key) || j["fit"][key].is_null()) continue;
      const auto& v = j["fit"][key];
      if (!v.is_number() || !std::isfinite(v.get<double>()) ||
          v.get<double>() < 0) {
        return bad(std::string("/fit/") + key +
                   " must be a finite number >= 0 or null");
      }
      *out = v.get<double>();
    }
  }
  return file;
}

}  // namespace

Status CheckParameterFile(const ParameterFile& file,
                          const std::string& model_name,
                          const std::vector<ParameterSpec>& specs,
                          const std::string& path) {
  if (file.values.num_slots() != static_cast<int>(specs.size())) {
    return InvalidInput(path + ": the file has " +
                        std::to_string(file.values.num_slots()) +
                        " parameters per device; model '" + model_name +
                        "' has " + std::to_string(specs.size()));
  }
  for (size_t s = 0; s < specs.size(); ++s) {
    if (file.parameter_names[s] != specs[s].name) {
      return InvalidInput(path + ": parameter " + std::to_string(s + 1) +
                          " is '" + file.parameter_names[s] + "'; model '" +
                          model_name + "' expects '" + specs[s].name + "'");
    }
  }
  return Status::Ok();
}

Status CheckParameterFile(const ParameterFile& file, const Model& model,
                          const std::string& path) {
  return CheckParameterFile(file, model.name(), model.parameters(), path);
}

ParameterValues MapParameters(const ParameterFile& file,
                              const PairObservations& obs,
                              std::vector<std::string>* missing) {
  return MapParameters(file, obs.devices, missing);
}

ParameterValues MapParameters(const ParameterFile& file,
                              const DeviceRegistry& devices,
                              std::vector<std::string>* missing) {
  const int slots = file.values.num_slots();
  std::vector<double> zeros(slots, 0.0);
  ParameterValues out(devices.size(), zeros);
  std::unordered_map<std::string, int32_t> index;
  for (size_t d = 0; d < file.devices.size(); ++d) {
    index[file.devices[d]] = static_cast<int32_t>(d);
  }
  for (int32_t d = 0; d < devices.size(); ++d) {
    auto it = index.find(devices.name(d));
    for (int s = 0; s < slots; ++s) {
      if (it == index.end()) {
        out.set_status(d, s, ParameterStatus::kUnidentified);
      } else {
        out.value(d, s) = file.values.value(it->second, s);
        out.set_status(d, s, file.values.status(it->second, s));
      }
    }
    if (it == index.end() && missing) missing->push_back(devices.name(d));
  }
  return out;
}

}  // namespace macrocal
