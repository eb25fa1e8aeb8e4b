// The clock family's contribution to the registry: the model `clock`
// (offset and skew per clock from reference broadcasts, an event model) and
// the simulated network `clock`.
#ifndef MACROCAL_PLUGINS_CLOCK_CLOCK_PLUGIN_H_
#define MACROCAL_PLUGINS_CLOCK_CLOCK_PLUGIN_H_

#include "macrocal/registry.h"

namespace macrocal::clock {

Status RegisterClockPlugin(Registry& registry);

}  // namespace macrocal::clock

#endif  // MACROCAL_PLUGINS_CLOCK_CLOCK_PLUGIN_H_
