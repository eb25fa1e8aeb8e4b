// The ranging family's contribution to the registry: the models tof (the
// paper's eq. 7), tof-full (eq. 6) and rssi, and the simulated testbeds
// calamari, grid and random.
#ifndef MACROCAL_PLUGINS_RANGING_RANGING_PLUGIN_H_
#define MACROCAL_PLUGINS_RANGING_RANGING_PLUGIN_H_

#include "macrocal/registry.h"

namespace macrocal::ranging {

Status RegisterRangingPlugin(Registry& registry);

}  // namespace macrocal::ranging

#endif  // MACROCAL_PLUGINS_RANGING_RANGING_PLUGIN_H_
