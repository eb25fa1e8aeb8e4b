// Flags of fault detection, shared by `faults` and `fit --exclude-faults`
// (docs/faults.md):
//
//   --alpha A          family-wise false-alarm rate of each family of tests
//   --max-rounds N     exclusions at most
//
// (--sigma-from-weights, the a priori noise scale, is a constraint flag:
// constraint_flags.h.)
#ifndef MACROCAL_APPS_FAULT_FLAGS_H_
#define MACROCAL_APPS_FAULT_FLAGS_H_

#include <CLI/CLI.hpp>

#include "macrocal/fault_options.h"

namespace macrocal::cli {

struct FaultFlags {
  FaultOptions options;
  CLI::Option* max_rounds_option = nullptr;  // set by Add

  // Adds the flags to `app`; with `needs`, each of them requires it (fit:
  // --exclude-faults).
  void Add(CLI::App* app, CLI::Option* needs = nullptr);
};

}  // namespace macrocal::cli

#endif  // MACROCAL_APPS_FAULT_FLAGS_H_
