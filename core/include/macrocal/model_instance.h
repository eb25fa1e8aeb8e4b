// ModelInstance: a model created from the registry by name and options, of
// either kind (pair or event), with the plugin that made it and the checked
// options it was made with (those go into the parameter file).
#ifndef MACROCAL_MODEL_INSTANCE_H_
#define MACROCAL_MODEL_INSTANCE_H_

#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "macrocal/event_model.h"
#include "macrocal/model.h"
#include "macrocal/registry.h"
#include "macrocal/status.h"

namespace macrocal {

struct ModelInstance {
  const ModelPlugin* plugin = nullptr;
  nlohmann::json options;             // checked against the specs
  std::unique_ptr<Model> pair;        // kind pairs
  std::unique_ptr<EventModel> event;  // kind events

  ObservationKind kind() const { return plugin->kind; }
  const std::string& name() const { return plugin->name; }
  const std::vector<ParameterSpec>& parameters() const {
    return pair ? pair->parameters() : event->parameters();
  }
  // The options the model reports (Model::options / EventModel::options).
  nlohmann::json model_options() const {
    return pair ? pair->options() : event->options();
  }
  // What a device is called in each role, e.g. {"transmitter", "receiver"}
  // or {"sensor"}.
  std::vector<std::string> roles() const {
    return pair ? pair->roles()
                : std::vector<std::string>{event->device_kind()};
  }
  // The unit of a calibrated value and of the fit's residuals.
  std::string calibrated_unit() const {
    return pair ? pair->calibrated_unit() : event->unit();
  }
  std::string residual_unit() const {
    return pair ? pair->residual_unit() : event->unit();
  }
};

// The model `name` with `options` (checked against the plugin's specs and
// completed with their defaults).
Result<ModelInstance> CreateModel(const Registry& registry,
                                  const std::string& name,
                                  const nlohmann::json& options);

}  // namespace macrocal

#endif  // MACROCAL_MODEL_INSTANCE_H_
