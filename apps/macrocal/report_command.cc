// macrocal report: one self-contained HTML page for a fit (figures, notes,
// the comparison of methods), written by the Python package's
// macrocal.report module, which this command runs with the package on its
// path: `python3 -m macrocal.report --params P DATA -o OUT [--no-compare]`.
//
// The package is looked for beside the program: installed
// (<prefix>/bin/macrocal → <prefix>/lib/python3.X/dist-packages/macrocal,
// MACROCAL_PYTHON_FROM_BIN from apps/python/CMakeLists.txt) or in the build
// tree (build/X/apps/macrocal → build/X/python/macrocal).
// The interpreter is $MACROCAL_PYTHON, else Debian's /usr/bin/python3
// (where apps/scripts/setup.sh installs numpy, pandas and matplotlib),
// else python3 on the PATH.
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "cli_common.h"
#include "commands.h"

namespace macrocal::cli {
namespace {

struct ReportArgs {
  std::string params;
  std::string input;
  std::string output;
  std::string positions;
  bool no_compare = false;
  int folds = 5;
};

bool IsFile(const std::string& path) {
  struct stat st;
  return ::stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}

// The folder holding this program ("" if it cannot be told).
std::string ProgramDirectory() {
  std::vector<char> buffer(4096);
  const ssize_t n = ::readlink("/proc/self/exe", buffer.data(), buffer.size());
  if (n <= 0 || static_cast<size_t>(n) >= buffer.size()) return "";
  std::string path(buffer.data(), static_cast<size_t>(n));
  const size_t slash = path.rfind('/');
  return slash == std::string::npos ? "" : path.substr(0, slash);
}

// The folder that holds the package `macrocal` ("" if none).
std::string PackageDirectory() {
  const std::string dir = ProgramDirectory();
  if (dir.empty()) return "";
#ifdef MACROCAL_PYTHON_FROM_BIN
  const std::string installed = dir + "/" MACROCAL_PYTHON_FROM_BIN;
#else
  const std::string installed;  // built without the Python package
#endif
  for (const std::string& candidate : {installed, dir + "/../python"}) {
    if (!candidate.empty() && IsFile(candidate + "/macrocal/__init__.py")) {
      return candidate;
    }
  }
  return "";
}

std::string Interpreter() {
  if (const char* chosen = std::getenv("MACROCAL_PYTHON");
      chosen != nullptr && *chosen != '\0') {
    return chosen;
  }
  return IsFile("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
}

int RunReport(const ReportArgs& args) {
  const std::string package = PackageDirectory();
  if (package.empty()) {
    return Fail("report",
                Status(StatusCode::kNotFound,
                       "the Python package macrocal was not found beside the "
                       "program (it is built with -DMACROCAL_BUILD_PYTHON=ON, "
                       "the default, and installed by cmake --install)"));
  }
  const char* old_path = std::getenv("PYTHONPATH");
  const std::string python_path =
      package + (old_path != nullptr && *old_path != '\0'
                     ? ":" + std::string(old_path)
                     : std::string());
  ::setenv("PYTHONPATH", python_path.c_str(), 1);
  std::vector<std::string> words = {Interpreter(),
                                    "-m",
                                    "macrocal.report",
                                    "--params",
                                    args.params,
                                    args.input,
                                    "-o",
                                    args.output,
                                    "--folds",
                                    std::to_string(args.folds)};
  if (args.no_compare) words.push_back("--no-compare");
  if (!args.positions.empty()) {
    words.push_back("--positions");
    words.push_back(args.positions);
  }
  std::vector<char*> argv;
  for (std::string& w : words) argv.push_back(w.data());
  argv.push_back(nullptr);
  ::execvp(argv[0], argv.data());
  return Fail("report",
              Status(StatusCode::kNotFound,
                     "cannot run " + words[0] + ": " + std::strerror(errno) +
                         " (apps/scripts/setup.sh installs python3 with "
                         "numpy, pandas and matplotlib)"));
}

}  // namespace

void AddReportCommand(CLI::App& app, const CommandLine& line, Action* run) {
  (void)line;
  auto args = std::make_shared<ReportArgs>();
  CLI::App* cmd = app.add_subcommand(
      "report",
      "one self-contained HTML page for a fit: figures, notes, flagged "
      "devices and the comparison of methods");
  cmd->add_option("--params", args->params,
                  "Parameter file written by `macrocal fit -o`")
      ->required();
  cmd->add_option("input", args->input, "Observation file the fit used")
      ->required();
  cmd->add_option("-o,--output", args->output, "HTML file to write")
      ->required();
  cmd->add_flag("--no-compare", args->no_compare,
                "Leave out the comparison of methods (it refits every method "
                "with k-fold cross-validation)");
  cmd->add_option("--positions", args->positions,
                  "Device positions (CSV device,x,y[,z]) to draw the network "
                  "at; default: classical MDS of the true distances");
  cmd->add_option("--folds", args->folds,
                  "Folds of the comparison's held-out evaluation (0: none)")
      ->check(CLI::Range(0, 1000))
      ->capture_default_str();
  cmd->callback([args, run] { *run = [args] { return RunReport(*args); }; });
}

}  // namespace macrocal::cli
