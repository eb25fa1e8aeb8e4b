// The plugins that ship with macrocal, registered explicitly: one line per
// model family in builtin_plugins.cc.
#ifndef MACROCAL_PLUGINS_BUILTIN_BUILTIN_PLUGINS_H_
#define MACROCAL_PLUGINS_BUILTIN_BUILTIN_PLUGINS_H_

#include "macrocal/registry.h"

namespace macrocal {

// Registers every built-in model and simulator into `registry`.
Status RegisterBuiltinPlugins(Registry& registry);

// A registry with the built-in plugins.
const Registry& BuiltinRegistry();

}  // namespace macrocal

#endif  // MACROCAL_PLUGINS_BUILTIN_BUILTIN_PLUGINS_H_
