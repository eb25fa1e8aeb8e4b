// ParseParameterFile (and what reads its result: CheckParameterFile,
// AnchorHolds, the model's creation from its options): a file is refused
// naming it, or read into values that keep their promises (valid, distinct
// device ids; distinct parameter names; finite values wherever usable;
// the fit's noise figures NaN or finite and >= 0); written back as JSON it
// reads as the same file.
#include <cmath>
#include <set>
#include <string>
#include <string_view>
#include <utility>

#include "builtin/builtin_plugins.h"
#include "fuzz/fuzz_support.h"
#include "macrocal/constraints.h"
#include "macrocal/device_registry.h"
#include "macrocal/model_instance.h"
#include "macrocal/parameter_file.h"

namespace macrocal::fuzz {
namespace {

nlohmann::json ToJson(const ParameterFile& file) {
  nlohmann::json j;
  j["format"] = "macrocal-parameters";
  j["version"] = 1;
  j["model"]["name"] = file.model;
  j["model"]["options"] = file.model_options;
  j["parameters"] = nlohmann::json::array();
  for (const std::string& p : file.parameter_names) {
    j["parameters"].push_back({{"name", p}, {"default", 0.0}});
  }
  j["devices"] = nlohmann::json::array();
  for (size_t d = 0; d < file.devices.size(); ++d) {
    nlohmann::json device;
    device["id"] = file.devices[d];
    device["parameters"] = nlohmann::json::object();
    for (size_t s = 0; s < file.parameter_names.size(); ++s) {
      const int32_t di = static_cast<int32_t>(d);
      const int slot = static_cast<int>(s);
      nlohmann::json p;
      p["status"] = ToString(file.values.status(di, slot));
      p["value"] = file.values.usable(di, slot)
                       ? nlohmann::json(file.values.value(di, slot))
                       : nlohmann::json(nullptr);
      device["parameters"][file.parameter_names[s]] = p;
    }
    j["devices"].push_back(device);
  }
  j["fit"] = nlohmann::json::object();
  if (std::isfinite(file.noise_scale))
    j["fit"]["noise_scale"] = file.noise_scale;
  if (std::isfinite(file.reduced_chi2)) {
    j["fit"]["reduced_chi2"] = file.reduced_chi2;
  }
  if (std::isfinite(file.fit_observations)) {
    j["fit"]["observations"] = file.fit_observations;
  }
  if (std::isfinite(file.fit_unknowns)) {
    j["fit"]["unknowns"] = file.fit_unknowns;
  }
  return j;
}

bool Same(const ParameterFile& a, const ParameterFile& b) {
  if (a.model != b.model || a.model_options != b.model_options ||
      a.parameter_names != b.parameter_names || a.devices != b.devices ||
      a.values.num_devices() != b.values.num_devices() ||
      a.values.num_slots() != b.values.num_slots()) {
    return false;
  }
  // The fit's noise figures: NaN (absent) on both sides, or equal.
  for (auto [x, y] : {std::pair{a.noise_scale, b.noise_scale},
                      std::pair{a.reduced_chi2, b.reduced_chi2},
                      std::pair{a.fit_observations, b.fit_observations},
                      std::pair{a.fit_unknowns, b.fit_unknowns}}) {
    if (std::isnan(x) != std::isnan(y) || (!std::isnan(x) && x != y)) {
      return false;
    }
  }
  for (int32_t d = 0; d < a.values.num_devices(); ++d) {
    for (int s = 0; s < a.values.num_slots(); ++s) {
      if (a.values.status(d, s) != b.values.status(d, s)) return false;
      if (a.values.usable(d, s) && a.values.value(d, s) != b.values.value(d, s))
        return false;
    }
  }
  return true;
}

}  // namespace

void FuzzParameterFile(std::string_view data) {
  const std::string name = "params.json";
  Result<ParameterFile> read = ParseParameterFile(data, name);
  if (!read.ok()) {
    CheckNamesInput(read.status(), name, "");
    return;
  }
  const ParameterFile& file = *read;
  const size_t slots = file.parameter_names.size();
  FUZZ_CHECK(static_cast<size_t>(file.values.num_slots()) == slots &&
                 file.values.num_devices() ==
                     static_cast<int32_t>(file.devices.size()),
             "values of another shape than the names");
  FUZZ_CHECK(std::set<std::string>(file.parameter_names.begin(),
                                   file.parameter_names.end())
                     .size() == slots,
             "a parameter name listed twice");
  FUZZ_CHECK(
      std::set<std::string>(file.devices.begin(), file.devices.end()).size() ==
          file.devices.size(),
      "a device listed twice");
  for (const std::string& id : file.devices) {
    FUZZ_CHECK(InvalidDeviceId(id) == nullptr,
               "device id " + QuotedForMessage(id) + " accepted");
  }
  for (double v : {file.noise_scale, file.reduced_chi2, file.fit_observations,
                   file.fit_unknowns}) {
    FUZZ_CHECK(std::isnan(v) || (std::isfinite(v) && v >= 0),
               "a fit noise figure that is not NaN or finite and >= 0");
  }
  for (int32_t d = 0; d < file.values.num_devices(); ++d) {
    for (int s = 0; s < file.values.num_slots(); ++s) {
      FUZZ_CHECK(
          !file.values.usable(d, s) || std::isfinite(file.values.value(d, s)),
          "a usable value that is not finite");
    }
  }

  // Written back and read again: the same file.
  const std::string written = ToJson(file).dump();
  Result<ParameterFile> again = ParseParameterFile(written, "again.json");
  FUZZ_CHECK(again.ok(), "written back, the file is refused: " +
                             again.status().message() + "\n" + written);
  FUZZ_CHECK(Same(file, *again), "written back, the file differs:\n" + written);

  // Against the model it names, as `apply` and `fit --anchors` use it.
  if (BuiltinRegistry().FindModel(file.model) == nullptr) return;
  Result<ModelInstance> model =
      CreateModel(BuiltinRegistry(), file.model, file.model_options);
  if (!model.ok()) return;
  Status check =
      CheckParameterFile(file, model->name(), model->parameters(), name);
  if (!check.ok()) {
    CheckNamesInput(check, name, "");
    return;
  }
  DeviceRegistry devices;
  for (const std::string& id : file.devices) devices.Intern(id);
  Result<std::vector<HeldParameter>> holds =
      AnchorHolds(file, name, *model, devices);
  if (!holds.ok()) {
    CheckNamesInput(holds.status(), name, "");
    return;
  }
  for (const HeldParameter& h : *holds) {
    FUZZ_CHECK(devices.Find(h.device) >= 0, "a hold on an unknown device");
    FUZZ_CHECK(FindParameter(model->parameters(), h.parameter) >= 0,
               "a hold on an unknown parameter");
    FUZZ_CHECK(std::isfinite(h.value), "a hold at a value that is not finite");
  }
}

}  // namespace macrocal::fuzz

MACROCAL_FUZZ_TARGET(FuzzParameterFile)
