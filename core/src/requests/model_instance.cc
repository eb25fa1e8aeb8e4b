#include "macrocal/model_instance.h"

namespace macrocal {

Result<ModelInstance> CreateModel(const Registry& registry,
                                  const std::string& name,
                                  const nlohmann::json& options) {
  Result<const ModelPlugin*> plugin = registry.Model(name);
  if (!plugin.ok()) return plugin.status();
  Result<nlohmann::json> checked =
      CheckOptions((*plugin)->options, options, "model '" + name + "'");
  if (!checked.ok()) return checked.status();
  ModelInstance instance;
  instance.plugin = *plugin;
  instance.options = *checked;
  if ((*plugin)->kind == ObservationKind::kPairs) {
    Result<std::unique_ptr<Model>> m = (*plugin)->create_pair_model(*checked);
    if (!m.ok()) return m.status();
    instance.pair = std::move(m).value();
  } else {
    Result<std::unique_ptr<EventModel>> m =
        (*plugin)->create_event_model(*checked);
    if (!m.ok()) return m.status();
    instance.event = std::move(m).value();
  }
  return instance;
}

}  // namespace macrocal
