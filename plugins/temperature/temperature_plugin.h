// The temperature family's contribution to the registry: the model
// `temperature` (offset and gain per sensor from readings of a shared
// stimulus, an event model) and the simulated array `temperature` (also
// `array`).
#ifndef MACROCAL_PLUGINS_TEMPERATURE_TEMPERATURE_PLUGIN_H_
#define MACROCAL_PLUGINS_TEMPERATURE_TEMPERATURE_PLUGIN_H_

#include "macrocal/registry.h"

namespace macrocal::temperature {

Status RegisterTemperaturePlugin(Registry& registry);

}  // namespace macrocal::temperature

#endif  // MACROCAL_PLUGINS_TEMPERATURE_TEMPERATURE_PLUGIN_H_
