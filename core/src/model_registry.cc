#include "macrocal/model_registry.h"

namespace macrocal {

Status ModelRegistry::Register(const std::string& name, std::string summary,
                               Factory f) {
  if (entries_.count(name)) {
    return InvalidArgument("model '" + name + "' is registered twice");
  }
  entries_[name] = Entry{std::move(summary), std::move(f)};
  return Status::Ok();
}

Result<std::unique_ptr<Model>> ModelRegistry::Create(
    const std::string& name, const nlohmann::json& options) const {
  auto it = entries_.find(name);
  if (it == entries_.end()) {
    std::string known;
    for (const auto& [n, e] : entries_)
      known += (known.empty() ? "" : ", ") + n;
    return Status(StatusCode::kInvalidArgument,
                  "unknown model '" + name + "' (known: " + known + ")");
  }
  return it->second.factory(options);
}

std::vector<std::string> ModelRegistry::Names() const {
  std::vector<std::string> names;
  for (const auto& [n, e] : entries_) names.push_back(n);
  return names;
}

const std::string& ModelRegistry::Summary(const std::string& name) const {
  static const std::string kEmpty;
  auto it = entries_.find(name);
  return it == entries_.end() ? kEmpty : it->second.summary;
}

}  // namespace macrocal
