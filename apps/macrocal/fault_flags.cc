#include "fault_flags.h"

namespace macrocal::cli {

void FaultFlags::Add(CLI::App* app, CLI::Option* needs) {
  CLI::Option* alpha =
      app->add_option("--alpha", options.alpha,
                      "family-wise false-alarm rate of each family of tests "
                      "(global; readings; devices)")
          ->capture_default_str();
  CLI::Option* rounds =
      app->add_option("--max-rounds", options.max_rounds, "exclusions at most")
          ->capture_default_str();
  max_rounds_option = rounds;
  if (needs != nullptr) {
    alpha->needs(needs);
    rounds->needs(needs);
  }
}

}  // namespace macrocal::cli
