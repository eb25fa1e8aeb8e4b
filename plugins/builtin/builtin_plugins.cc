#include "builtin/builtin_plugins.h"

#include <cstdio>
#include <cstdlib>

#include "clock/clock_plugin.h"
#include "ranging/ranging_plugin.h"
#include "temperature/temperature_plugin.h"

namespace macrocal {

Status RegisterBuiltinPlugins(Registry& registry) {
  for (Status (*add)(Registry&) :
       {&ranging::RegisterRangingPlugin, &clock::RegisterClockPlugin,
        &temperature::RegisterTemperaturePlugin}) {
    if (Status s = add(registry); !s.ok()) return s;
  }
  return Status::Ok();
}

const Registry& BuiltinRegistry() {
  static const Registry* registry = [] {
    auto* r = new Registry;
    if (Status s = RegisterBuiltinPlugins(*r); !s.ok()) {
      // A plugin that cannot register is a programming error of the build.
      std::fprintf(stderr, "macrocal: internal: %s\n", s.message().c_str());
      std::abort();
    }
    return r;
  }();
  return *registry;
}

}  // namespace macrocal
