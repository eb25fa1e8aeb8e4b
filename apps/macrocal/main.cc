// macrocal: relative calibration of sensor networks from the command line.
#include <exception>
#include <iostream>
#include <new>
#include <stdexcept>
#include <string>

#include "commands.h"
#include "macrocal/signal_cleanup.h"

namespace {

// The subcommand CLI11 selected, for messages.
std::string CommandName(const CLI::App& app) {
  const auto selected = app.get_subcommands();
  return selected.empty() ? std::string("macrocal")
                          : "macrocal " + selected.front()->get_name();
}

// Runs the action; an exception that escapes it becomes a message and an
// exit code instead of an abort: 1 when memory ran out, 2 otherwise.
int RunGuarded(const macrocal::cli::Action& run, const std::string& command) {
  try {
    return run();
  } catch (const std::bad_alloc&) {
    std::cerr << command << ": error: out of memory\n";
    return 1;
  } catch (const std::length_error&) {  // a size beyond what can be allocated
    std::cerr << command << ": error: out of memory\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << command << ": error: " << e.what() << "\n";
    return 2;
  } catch (...) {
    std::cerr << command << ": error: unexpected failure\n";
    return 2;
  }
}

}  // namespace

int main(int argc, char** argv) {
  macrocal::InstallSignalCleanup();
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
  } catch (const std::exception& e) {
    std::cerr << "macrocal: error: " << e.what() << "\n";
    return 2;
  }
  return run ? RunGuarded(run, CommandName(app)) : 2;
}
