#include "builtin/builtin_models.h"

#include "clock/clock_model.h"
#include "ranging/rssi_model.h"
#include "ranging/tof_full_model.h"
#include "ranging/tof_model.h"

namespace macrocal {

void RegisterBuiltinModels(ModelRegistry& registry) {
  (void)registry.Register(
      "tof",
      "time-of-flight ranging: d* = B_T + B_R + (G_T + G_R) d (paper eq. 7)",
      &ranging::TofModel::Create);
  (void)registry.Register(
      "rssi",
      "received signal strength: RSSI = P_T + G_R - 10 eta log10(d*) (dBm, "
      "m); calibrated value: the distance estimate",
      &ranging::RssiModel::Create);
  (void)registry.Register(
      "clock",
      "clock offset and skew from reference broadcasts: global = local + "
      "offset + skew*1e-6*(local - centre)",
      &clock::ClockModel::Create);
  (void)registry.Register(
      "tof-full",
      "time-of-flight ranging with frequency mismatch: d* = B_T + B_R + "
      "(G_T + G_R) d + k |F_T - F_R| d (paper eq. 6, nonlinear)",
      &ranging::TofFullModel::Create);
}

const ModelRegistry& BuiltinModels() {
  static const ModelRegistry* registry = [] {
    auto* r = new ModelRegistry;
    RegisterBuiltinModels(*r);
    return r;
  }();
  return *registry;
}

}  // namespace macrocal
