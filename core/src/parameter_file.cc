// Reading and checking the parameter file (macrocal/parameter_file.h); the
// writer is parameter_file_writer.cc.
#include "macrocal/parameter_file.h"

#include <cmath>
#include <unordered_map>

#include "macrocal/device_registry.h"
#include "macrocal/input_file.h"
#include "parameter_file_format.h"

namespace macrocal {
namespace {

using parameter_file_internal::kFormat;
using parameter_file_internal::kVersion;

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

}  // namespace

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
