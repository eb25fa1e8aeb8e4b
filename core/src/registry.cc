#include "macrocal/registry.h"

#include <algorithm>
#include <cmath>
#include <set>

#include "macrocal/csv_table.h"
#include "macrocal/name_table.h"

namespace macrocal {
namespace {

std::string Names(const std::vector<std::string>& names) {
  std::string out;
  for (const std::string& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

template <typename Map>
std::string KnownNames(const Map& map) {
  std::vector<std::string> names;
  for (const auto& [name, plugin] : map) names.push_back(name);
  return Names(names);
}

std::string OptionNames(const std::vector<OptionSpec>& specs) {
  std::vector<std::string> names;
  for (const OptionSpec& s : specs) names.push_back(s.name);
  return Names(names);
}

const OptionSpec* FindSpec(const std::vector<OptionSpec>& specs,
                           const std::string& name) {
  for (const OptionSpec& s : specs) {
    if (s.name == name) return &s;
  }
  return nullptr;
}

constexpr NameTable<ObservationKind, 2> kKindNames{
    {{ObservationKind::kPairs, "pairs"}, {ObservationKind::kEvents, "events"}},
    "observation kind"};
constexpr NameTable<OptionSpec::Type, 4> kTypeNames{
    {{OptionSpec::Type::kBool, "true or false"},
     {OptionSpec::Type::kNumber, "a number"},
     {OptionSpec::Type::kInteger, "an integer"},
     {OptionSpec::Type::kString, "text"}},
    "option type"};

}  // namespace

const char* ToString(ObservationKind kind) { return kKindNames.Name(kind); }

const char* ToString(OptionSpec::Type type) { return kTypeNames.Name(type); }

Status Registry::Add(ModelPlugin plugin) {
  if (plugin.name.empty()) return InvalidArgument("a model needs a name");
  if (models_.count(plugin.name)) {
    return InvalidArgument("model '" + plugin.name + "' is registered twice");
  }
  const bool pairs = plugin.kind == ObservationKind::kPairs;
  if (pairs != static_cast<bool>(plugin.create_pair_model) ||
      pairs == static_cast<bool>(plugin.create_event_model)) {
    return InvalidArgument("model '" + plugin.name +
                           "': give exactly the factory of its kind (" +
                           ToString(plugin.kind) + ")");
  }
  if (plugin.methods.empty()) {
    return InvalidArgument("model '" + plugin.name + "' lists no method");
  }
  // Folds must keep together what one observation shares: an event's
  // readings, or a directed pair's repeated observations.
  if ((plugin.split == SplitRule::kEvent) == pairs) {
    return InvalidArgument(
        "model '" + plugin.name + "': its fold rule (" +
        (plugin.split == SplitRule::kEvent ? "by event" : "by directed pair") +
        ") does not fit its observations (" + ToString(plugin.kind) + ")");
  }
  std::set<std::string> seen;
  for (const OptionSpec& s : plugin.options) {
    if (!seen.insert(s.name).second) {
      return InvalidArgument("model '" + plugin.name + "': option '" + s.name +
                             "' is declared twice");
    }
  }
  std::string name = plugin.name;
  if (default_model_.empty()) default_model_ = name;
  models_.emplace(std::move(name), std::move(plugin));
  return Status::Ok();
}

Status Registry::Add(SimulatorPlugin plugin) {
  if (plugin.layout.empty() || !plugin.run) {
    return InvalidArgument("a simulator needs a layout name and a function");
  }
  if (simulators_.count(plugin.layout)) {
    return InvalidArgument("simulator layout '" + plugin.layout +
                           "' is registered twice");
  }
  std::string layout = plugin.layout;
  simulators_.emplace(std::move(layout), std::move(plugin));
  return Status::Ok();
}

const ModelPlugin* Registry::FindModel(const std::string& name) const {
  auto it = models_.find(name);
  return it == models_.end() ? nullptr : &it->second;
}

const SimulatorPlugin* Registry::FindSimulator(
    const std::string& layout) const {
  auto it = simulators_.find(layout);
  return it == simulators_.end() ? nullptr : &it->second;
}

Result<const ModelPlugin*> Registry::Model(const std::string& name) const {
  if (const ModelPlugin* p = FindModel(name)) return p;
  return InvalidArgument("unknown model '" + name +
                         "' (known: " + KnownNames(models_) + ")");
}

Result<const SimulatorPlugin*> Registry::Simulator(
    const std::string& layout) const {
  if (const SimulatorPlugin* p = FindSimulator(layout)) return p;
  return InvalidArgument("unknown layout '" + layout +
                         "' (known: " + KnownNames(simulators_) + ")");
}

std::vector<const ModelPlugin*> Registry::models() const {
  std::vector<const ModelPlugin*> out;
  for (const auto& [name, plugin] : models_) out.push_back(&plugin);
  return out;
}

std::vector<const SimulatorPlugin*> Registry::simulators() const {
  std::vector<const SimulatorPlugin*> out;
  for (const auto& [layout, plugin] : simulators_) out.push_back(&plugin);
  return out;
}

Status CheckMethod(const ModelPlugin& plugin, Method method) {
  if (std::find(plugin.methods.begin(), plugin.methods.end(), method) !=
      plugin.methods.end()) {
    return Status::Ok();
  }
  std::vector<std::string> names;
  for (Method m : plugin.methods) names.push_back(ToString(m));
  return InvalidArgument(std::string("method '") + ToString(method) +
                         "' is not available for model '" + plugin.name +
                         "' (" + Names(names) + ")");
}

Result<nlohmann::json> CheckOptions(const std::vector<OptionSpec>& specs,
                                    const nlohmann::json& given,
                                    const std::string& owner) {
  if (!given.is_null() && !given.is_object()) {
    return InvalidArgument(owner + ": options must be a JSON object, got " +
                           std::string(given.type_name()));
  }
  nlohmann::json out = nlohmann::json::object();
  if (given.is_object()) {
    for (const auto& [key, value] : given.items()) {
      const OptionSpec* spec = FindSpec(specs, key);
      if (spec == nullptr) {
        return InvalidArgument(owner + ": unknown option '" + key +
                               "' (options: " + OptionNames(specs) + ")");
      }
      bool ok = false;
      switch (spec->type) {
        case OptionSpec::Type::kBool:
          ok = value.is_boolean();
          break;
        case OptionSpec::Type::kNumber:
          ok = value.is_number() && std::isfinite(value.get<double>());
          break;
        case OptionSpec::Type::kInteger:
          ok = value.is_number_integer() ||
               (value.is_number_float() &&
                std::floor(value.get<double>()) == value.get<double>() &&
                std::abs(value.get<double>()) < 9e15);
          break;
        case OptionSpec::Type::kString:
          ok = value.is_string();
          break;
      }
      // Options filled from data may be structured (an object of centres).
      if (!ok && !spec->from_data) {
        return InvalidArgument(owner + ": option '" + key + "' must be " +
                               ToString(spec->type) + ", got " + value.dump());
      }
      if (spec->type == OptionSpec::Type::kString && value.is_string() &&
          !spec->choices.empty() &&
          std::find(spec->choices.begin(), spec->choices.end(),
                    value.get<std::string>()) == spec->choices.end()) {
        return InvalidArgument(owner + ": option '" + key +
                               "' must be one of " + Names(spec->choices) +
                               ", got '" + value.get<std::string>() + "'");
      }
      out[key] =
          spec->type == OptionSpec::Type::kInteger && value.is_number_float()
              ? nlohmann::json(static_cast<int64_t>(value.get<double>()))
              : value;
    }
  }
  for (const OptionSpec& s : specs) {
    if (!out.contains(s.name) && !s.default_value.is_null()) {
      out[s.name] = s.default_value;
    }
  }
  return out;
}

Result<nlohmann::json> OptionsFromText(const std::vector<OptionSpec>& specs,
                                       const std::vector<std::string>& texts,
                                       const std::string& owner) {
  nlohmann::json out = nlohmann::json::object();
  for (const std::string& kv : texts) {
    const auto eq = kv.find('=');
    if (eq == std::string::npos) {
      return InvalidArgument(owner + ": expected key=value, got '" + kv + "'");
    }
    const std::string key = kv.substr(0, eq);
    const std::string value = kv.substr(eq + 1);
    const OptionSpec* spec = FindSpec(specs, key);
    if (spec == nullptr) {
      return InvalidArgument(owner + ": unknown option '" + key +
                             "' (options: " + OptionNames(specs) + ")");
    }
    switch (spec->type) {
      case OptionSpec::Type::kBool:
        if (value != "true" && value != "false") {
          return InvalidArgument(owner + ": option '" + key +
                                 "' must be true or false, got '" + value +
                                 "'");
        }
        out[key] = value == "true";
        break;
      case OptionSpec::Type::kNumber:
      case OptionSpec::Type::kInteger: {
        Result<double> v =
            ParseFiniteDouble(value, owner + ": option " + key, "the value");
        if (!v.ok()) return v.status();
        out[key] = *v;
        break;
      }
      case OptionSpec::Type::kString:
        out[key] = value;
        break;
    }
  }
  return CheckOptions(specs, out, owner);
}

}  // namespace macrocal
