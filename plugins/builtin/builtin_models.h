// The models that ship with macrocal, registered explicitly.
#ifndef MACROCAL_PLUGINS_BUILTIN_BUILTIN_MODELS_H_
#define MACROCAL_PLUGINS_BUILTIN_BUILTIN_MODELS_H_

#include "macrocal/model_registry.h"

namespace macrocal {

// Registers every built-in model ("tof", ...) into `registry`.
void RegisterBuiltinModels(ModelRegistry& registry);

// A registry with the built-in models.
const ModelRegistry& BuiltinModels();

}  // namespace macrocal

#endif  // MACROCAL_PLUGINS_BUILTIN_BUILTIN_MODELS_H_
