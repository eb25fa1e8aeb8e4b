// macrocal: relative calibration of sensor networks from the command line.
#include "builtin/builtin_plugins.h"
#include "cli.h"
#include "macrocal/signal_cleanup.h"

int main(int argc, char** argv) {
  macrocal::InstallSignalCleanup();
  return macrocal::cli::RunCli(argc, argv, macrocal::BuiltinRegistry());
}
