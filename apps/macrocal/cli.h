// The macrocal command line over a registry of plugins: every subcommand
// learns its models, their options and the simulator layouts from it, so a
// registry with one more plugin gives a command line with one more model
// (tests register test-only plugins this way).
#ifndef MACROCAL_APPS_CLI_H_
#define MACROCAL_APPS_CLI_H_

#include "macrocal/registry.h"

namespace macrocal::cli {

// Parses the command line and runs the subcommand; returns the exit code.
// Every exception that escapes a command becomes a message and an exit
// code (1 when memory ran out, 2 otherwise), never an abort.
int RunCli(int argc, char** argv, const Registry& registry);

}  // namespace macrocal::cli

#endif  // MACROCAL_APPS_CLI_H_
