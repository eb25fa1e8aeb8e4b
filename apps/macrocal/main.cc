// macrocal: relative calibration of sensor networks from the command line.
#include <iostream>

#include "commands.h"

int main(int argc, char** argv) {
  CLI::App app{
      "macrocal: relative calibration of sensor networks as parameter "
      "estimation (Whitehouse & Culler, WSNA 2002)"};
  app.set_version_flag("--version", "macrocal 0.1.0");
  app.require_subcommand(1);
  macrocal::cli::Action run;
  macrocal::cli::AddSimulateCommand(app, &run);
  macrocal::cli::AddFitCommand(app, &run);
  macrocal::cli::AddApplyCommand(app, &run);
  macrocal::cli::AddCompareCommand(app, &run);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  return run ? run() : 2;
}
