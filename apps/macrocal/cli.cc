#include "cli.h"

#include <algorithm>
#include <exception>
#include <iostream>
#include <new>
#include <stdexcept>
#include <string>

#include "commands.h"
#include "help.h"

namespace macrocal::cli {
namespace {

// The subcommand CLI11 selected, for messages.
std::string CommandName(const CLI::App& app) {
  const auto selected = app.get_subcommands();
  return selected.empty() ? std::string("macrocal")
                          : "macrocal " + selected.front()->get_name();
}

// Runs the action; an exception that escapes it becomes a message and an
// exit code instead of an abort: 1 when memory ran out, 2 otherwise.
int RunGuarded(const Action& run, const std::string& command) {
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

int RunCli(int argc, char** argv, const Registry& registry) {
  CLI::App app{
      "macrocal: relative calibration of sensor networks as parameter "
      "estimation (Whitehouse & Culler, WSNA 2002)"};
  app.set_version_flag("--version", "macrocal " MACROCAL_VERSION);
  app.require_subcommand(1);
  const CommandLine line{argc, argv, &registry};
  Action run;
  try {
    AddSimulateCommand(app, line, &run);
    AddFitCommand(app, line, &run);
    AddApplyCommand(app, line, &run);
    AddCompareCommand(app, line, &run);
    AddFaultsCommand(app, line, &run);
    AddModelsCommand(app, line, &run);
    AddReportCommand(app, line, &run);
    AddDocsCommands(app, line, &run);
    app.footer(TopHelpFooter(registry));
    for (CLI::App* cmd : app.get_subcommands([](CLI::App*) { return true; })) {
      const std::string& name = cmd->get_name();
      if (name == "fit" || name == "compare" || name == "faults") {
        cmd->footer(ModelsHelp(registry));
      } else if (name == "simulate") {
        cmd->footer(LayoutsHelp(registry));
      }
    }
    if (argc >= 2 && std::string(argv[1]) == "--help-all") {
      std::cout << HelpAll(app);
      return 0;
    }
    // The first word names the command: an unknown one is said as such.
    const auto commands = app.get_subcommands([](CLI::App*) { return true; });
    if (argc >= 2 && argv[1][0] != '-' &&
        std::none_of(commands.begin(), commands.end(), [&](CLI::App* cmd) {
          return cmd->get_name() == argv[1];
        })) {
      std::cerr << UnknownCommand(app, argv[1]) << "\n";
      return 2;
    }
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

}  // namespace macrocal::cli
