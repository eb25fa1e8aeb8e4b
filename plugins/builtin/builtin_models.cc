#include "builtin/builtin_models.h"

#include "ranging/tof_full_model.h"
#include "ranging/tof_model.h"

namespace macrocal {

void RegisterBuiltinModels(ModelRegistry& registry) {
  (void)registry.Register(
      "tof",
      "time-of-flight ranging: d* = B_T + B_R + (G_T + G_R) d (paper eq. 7)",
      &ranging::TofModel::Create);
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
