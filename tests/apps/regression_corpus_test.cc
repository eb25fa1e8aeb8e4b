// The regression corpus (tests/regression/README.md): every case file in
// tests/regression/cases/ is one test, run through the real macrocal program
// (MACROCAL_CLI) in a scratch folder of its own, checking the exit code, the
// messages, that no input changed and that no temporary file was left.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace macrocal {
namespace {

namespace fs = std::filesystem;

const fs::path kCorpus = fs::path(MACROCAL_SOURCE_DIR) / "tests" / "regression";

// One directive of a case file: "key: value", in file order.
struct Directive {
  int line;
  std::string key;
  std::string value;
};

struct Case {
  std::string name;  // the file's stem
  fs::path file;
  std::vector<Directive> directives;
  std::string error;  // why the file could not be read
};

// gtest prints the parameter of a failing test.
void PrintTo(const Case& c, std::ostream* os) { *os << c.file.string(); }

std::string ReadBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string Trim(const std::string& text) {
  const size_t begin = text.find_first_not_of(" \t\r");
  if (begin == std::string::npos) return "";
  const size_t end = text.find_last_not_of(" \t\r");
  return text.substr(begin, end - begin + 1);
}

Case ReadCase(const fs::path& file) {
  Case c;
  c.file = file;
  c.name = file.stem().string();
  std::istringstream in(ReadBytes(file));
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    const std::string trimmed = Trim(line);
    if (trimmed.empty() || trimmed[0] == '#') continue;
    const size_t colon = trimmed.find(':');
    if (colon == std::string::npos) {
      c.error = file.string() + ":" + std::to_string(number) +
                ": expected 'key: value', found '" + trimmed + "'";
      return c;
    }
    c.directives.push_back({number, Trim(trimmed.substr(0, colon)),
                            Trim(trimmed.substr(colon + 1))});
  }
  return c;
}

std::vector<Case> AllCases() {
  std::vector<Case> cases;
  std::error_code error;
  for (const auto& entry : fs::directory_iterator(kCorpus / "cases", error)) {
    if (entry.path().extension() == ".case") {
      cases.push_back(ReadCase(entry.path()));
    }
  }
  std::sort(cases.begin(), cases.end(),
            [](const Case& a, const Case& b) { return a.name < b.name; });
  return cases;
}

// Splits at blanks; '...' and "..." quote (no escapes inside).
std::vector<std::string> SplitWords(const std::string& text) {
  std::vector<std::string> words;
  std::string word;
  bool in_word = false;
  char quote = 0;
  for (char ch : text) {
    if (quote != 0) {
      if (ch == quote) {
        quote = 0;
      } else {
        word += ch;
      }
    } else if (ch == '\'' || ch == '"') {
      quote = ch;
      in_word = true;
    } else if (ch == ' ' || ch == '\t') {
      if (in_word) words.push_back(word);
      word.clear();
      in_word = false;
    } else {
      word += ch;
      in_word = true;
    }
  }
  if (in_word) words.push_back(word);
  return words;
}

// {in} and {out} as the program sees them: relative to the case's folder,
// its working directory, so messages read "in/obs.csv".
std::string Expand(std::string text) {
  for (const auto& [from, to] :
       {std::pair<std::string, std::string>{"{in}", "in"}, {"{out}", "out"}}) {
    for (size_t at = text.find(from); at != std::string::npos;
         at = text.find(from, at + to.size())) {
      text.replace(at, from.size(), to);
    }
  }
  return text;
}

// "\n" and "\t" in `write` text; "\\" is a backslash.
std::string Unescape(const std::string& text) {
  std::string out;
  for (size_t i = 0; i < text.size(); ++i) {
    if (text[i] == '\\' && i + 1 < text.size()) {
      const char next = text[++i];
      out += next == 'n' ? '\n' : next == 't' ? '\t' : next;
    } else {
      out += text[i];
    }
  }
  return out;
}

struct Outcome {
  bool exited = false;
  int exit_code = -1;
  int signal = 0;
  bool timed_out = false;
  pid_t pid = -1;
  std::string out, err;
};

class RegressionCorpus : public ::testing::TestWithParam<Case> {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("macrocal_regression_" + std::to_string(::getpid()) + "_" +
            GetParam().name);
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "out");
    fs::copy(kCorpus / "inputs", dir_ / "in", fs::copy_options::recursive);
  }
  void TearDown() override {
    for (pid_t feeder : feeders_) {
      ::kill(feeder, SIGKILL);
      ::waitpid(feeder, nullptr, 0);
    }
    std::error_code ignored;
    for (const auto& entry : fs::recursive_directory_iterator(dir_, ignored)) {
      fs::permissions(entry.path(), fs::perms::owner_all, fs::perm_options::add,
                      ignored);
    }
    fs::remove_all(dir_, ignored);
  }

  fs::path At(const std::string& path) const { return dir_ / Expand(path); }

  // One `setup:` step; false (with a failure) when it cannot be done.
  bool Setup(const Directive& d) {
    const std::vector<std::string> w = SplitWords(d.value);
    const auto need = [&](size_t n) {
      if (w.size() == n) return true;
      ADD_FAILURE() << Where(d) << "setup '" << d.value << "' needs " << n - 1
                    << " argument(s)";
      return false;
    };
    std::error_code error;
    if (w.empty()) {
      ADD_FAILURE() << Where(d) << "empty setup";
      return false;
    }
    const std::string& op = w[0];
    if (op == "mkdir") {
      if (!need(2)) return false;
      fs::create_directories(At(w[1]), error);
    } else if (op == "copy") {
      if (!need(3)) return false;
      fs::copy_file(At(w[1]), At(w[2]), fs::copy_options::overwrite_existing,
                    error);
    } else if (op == "symlink") {  // like ln -s TARGET LINK
      if (!need(3)) return false;
      fs::create_symlink(Expand(w[1]), At(w[2]), error);
    } else if (op == "hardlink") {  // like ln TARGET LINK
      if (!need(3)) return false;
      fs::create_hard_link(At(w[1]), At(w[2]), error);
    } else if (op == "write") {  // write PATH TEXT (\n for a line break)
      if (w.size() < 2) return need(3);
      const size_t at = d.value.find(w[1]) + w[1].size();
      std::ofstream(At(w[1]), std::ios::binary)
          << Unescape(Trim(d.value.substr(at)));
    } else if (op == "fill") {  // fill PATH BYTES CHAR: no line break
      if (!need(4)) return false;
      std::ofstream(At(w[1]), std::ios::binary)
          << std::string(std::stoull(w[2]), w[3][0]);
    } else if (op == "chmod") {  // chmod OCTAL PATH
      if (!need(3)) return false;
      fs::permissions(At(w[2]), static_cast<fs::perms>(std::stoi(w[1], 0, 8)),
                      error);
    } else if (op == "fifo") {  // fifo PATH [SOURCE]: SOURCE's bytes, then EOF
      if (w.size() != 2 && !need(3)) return false;
      if (::mkfifo(At(w[1]).c_str(), 0644) != 0) {
        ADD_FAILURE() << Where(d) << "mkfifo: " << std::strerror(errno);
        return false;
      }
      StartFeeder(At(w[1]), w.size() == 3 ? ReadBytes(At(w[2])) : "");
    } else {
      ADD_FAILURE() << Where(d) << "unknown setup step '" << op << "'";
      return false;
    }
    if (error) {
      ADD_FAILURE() << Where(d) << "setup '" << d.value
                    << "': " << error.message();
      return false;
    }
    return true;
  }

  // A process that writes `content` into the FIFO once a reader opens it.
  void StartFeeder(const fs::path& fifo, const std::string& content) {
    const pid_t pid = ::fork();
    if (pid == 0) {
      ::signal(SIGPIPE, SIG_IGN);
      const int fd = ::open(fifo.c_str(), O_WRONLY);
      for (size_t done = 0; fd >= 0 && done < content.size();) {
        const ssize_t n =
            ::write(fd, content.data() + done, content.size() - done);
        if (n <= 0) break;
        done += static_cast<size_t>(n);
      }
      ::_exit(0);
    }
    feeders_.push_back(pid);
  }

  Outcome Run(const std::vector<std::string>& args,
              const std::string& stdin_path, long limit_kib,
              int timeout_s) const {
    const fs::path out = dir_ / ".stdout", err = dir_ / ".stderr";
    const pid_t pid = ::fork();
    if (pid == 0) {
      if (::chdir(dir_.c_str()) != 0) ::_exit(125);
      const int in =
          ::open(stdin_path.empty() ? "/dev/null" : Expand(stdin_path).c_str(),
                 O_RDONLY);
      const int o = ::open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      const int e = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      if (in < 0 || o < 0 || e < 0) ::_exit(125);
      ::dup2(in, 0);
      ::dup2(o, 1);
      ::dup2(e, 2);
      if (limit_kib > 0) {
        struct rlimit r {};
        r.rlim_cur = r.rlim_max = static_cast<rlim_t>(limit_kib) * 1024;
        ::setrlimit(RLIMIT_AS, &r);
      }
      std::vector<char*> argv;
      std::string program = MACROCAL_CLI;
      argv.push_back(program.data());
      std::vector<std::string> copies = args;
      for (std::string& a : copies) argv.push_back(a.data());
      argv.push_back(nullptr);
      ::execv(MACROCAL_CLI, argv.data());
      ::_exit(126);
    }
    Outcome r;
    r.pid = pid;
    int status = 0;
    const auto deadline =
        std::chrono::steady_clock::now() + std::chrono::seconds(timeout_s);
    while (::waitpid(pid, &status, WNOHANG) == 0) {
      if (std::chrono::steady_clock::now() > deadline) {
        ::kill(pid, SIGKILL);
        ::waitpid(pid, &status, 0);
        r.timed_out = true;
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    r.exited = WIFEXITED(status);
    r.exit_code = r.exited ? WEXITSTATUS(status) : -1;
    r.signal = WIFSIGNALED(status) ? WTERMSIG(status) : 0;
    r.out = ReadBytes(out);
    r.err = ReadBytes(err);
    return r;
  }

  std::string Where(const Directive& d) const {
    return GetParam().file.string() + ":" + std::to_string(d.line) + ": ";
  }

  fs::path dir_;
  std::vector<pid_t> feeders_;
};

TEST_P(RegressionCorpus, Case) {
  const Case& c = GetParam();
  ASSERT_TRUE(c.error.empty()) << c.error;
  std::vector<std::string> args;
  std::string stdin_path;
  long limit_kib = 0;
  int timeout_s = 60;
  bool has_args = false, has_exit = false;
  int expected_exit = 0;
  for (const Directive& d : c.directives) {
    if (d.key == "args") {
      args = SplitWords(Expand(d.value));
      has_args = true;
    } else if (d.key == "exit") {
      expected_exit = std::stoi(d.value);
      has_exit = true;
    } else if (d.key == "skip-if-root") {
      if (::geteuid() == 0) GTEST_SKIP() << d.value;
    } else if (d.key == "stdin") {
      stdin_path = d.value;
    } else if (d.key == "limit-as") {
      limit_kib = std::stol(d.value);
#if defined(__SANITIZE_ADDRESS__)
      // AddressSanitizer reserves terabytes of shadow address space at start,
      // so an address-space limit stops the program before main().
      GTEST_SKIP() << "address-space limit under AddressSanitizer";
#endif
    } else if (d.key == "timeout") {
      timeout_s = std::stoi(d.value);
    } else if (d.key != "setup" && d.key != "stderr" && d.key != "stdout" &&
               d.key != "unchanged" && d.key != "absent" && d.key != "exists" &&
               d.key != "link" && d.key != "contains" &&
               d.key != "description") {
      FAIL() << Where(d) << "unknown directive '" << d.key << "'";
    }
  }
  ASSERT_TRUE(has_args) << c.file << ": no 'args:'";
  ASSERT_TRUE(has_exit) << c.file << ": no 'exit:'";
  for (const Directive& d : c.directives) {
    if (d.key == "setup") {
      ASSERT_TRUE(Setup(d));
    }
  }
  std::map<std::string, std::string> before;
  for (const Directive& d : c.directives) {
    if (d.key == "unchanged") before[d.value] = ReadBytes(At(d.value));
  }

  const Outcome r = Run(args, stdin_path, limit_kib, timeout_s);
  std::string shown = "macrocal";
  for (const std::string& a : args) shown += " " + a;
  shown += "\nstderr: " + r.err;
  ASSERT_FALSE(r.timed_out) << "still running after " << timeout_s << " s\n"
                            << shown;
  ASSERT_TRUE(r.exited) << "killed by signal " << r.signal << " ("
                        << ::strsignal(r.signal) << ")\n"
                        << shown;
  EXPECT_EQ(r.exit_code, expected_exit) << shown;
  for (const Directive& d : c.directives) {
    const std::string text = Expand(d.value);
    if (d.key == "stderr") {
      EXPECT_NE(r.err.find(text), std::string::npos)
          << Where(d) << "stderr lacks '" << text << "'\n"
          << shown;
    } else if (d.key == "stdout") {
      EXPECT_NE(r.out.find(text), std::string::npos)
          << Where(d) << "stdout lacks '" << text << "'\nstdout: " << r.out;
    } else if (d.key == "unchanged") {
      EXPECT_EQ(ReadBytes(At(d.value)), before[d.value])
          << Where(d) << d.value << " changed";
    } else if (d.key == "absent") {
      std::error_code ignored;
      EXPECT_FALSE(fs::exists(fs::symlink_status(At(d.value), ignored)))
          << Where(d) << d.value << " exists";
    } else if (d.key == "exists") {
      EXPECT_TRUE(fs::exists(At(d.value)))
          << Where(d) << d.value << " does not exist";
    } else if (d.key == "link") {
      EXPECT_TRUE(fs::is_symlink(At(d.value)))
          << Where(d) << d.value << " is no longer a symbolic link";
    } else if (d.key == "contains") {  // contains: PATH TEXT
      const std::vector<std::string> w = SplitWords(d.value);
      ASSERT_GE(w.size(), 2u) << Where(d) << "contains: PATH TEXT";
      const std::string wanted =
          Trim(d.value.substr(d.value.find(w[0]) + w[0].size()));
      EXPECT_NE(ReadBytes(At(w[0])).find(wanted), std::string::npos)
          << Where(d) << w[0] << " lacks '" << wanted << "'";
    }
  }
  // Every input is still the same regular file, byte for byte.
  for (const auto& entry : fs::directory_iterator(kCorpus / "inputs")) {
    const fs::path copy = dir_ / "in" / entry.path().filename();
    EXPECT_TRUE(fs::is_regular_file(fs::symlink_status(copy)))
        << copy << " is no longer a regular file\n"
        << shown;
    EXPECT_EQ(ReadBytes(copy), ReadBytes(entry.path()))
        << "input " << entry.path().filename() << " changed\n"
        << shown;
  }
  // No temporary of this run was left behind.
  const std::string mark = ".tmp." + std::to_string(r.pid) + ".";
  for (const auto& entry : fs::recursive_directory_iterator(dir_)) {
    EXPECT_EQ(entry.path().filename().string().find(mark), std::string::npos)
        << "temporary left behind: " << entry.path() << "\n"
        << shown;
  }
}

std::string CaseName(const ::testing::TestParamInfo<Case>& info) {
  std::string name = info.param.name;
  for (char& ch : name) {
    if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
  }
  return name;
}

INSTANTIATE_TEST_SUITE_P(Corpus, RegressionCorpus,
                         ::testing::ValuesIn(AllCases()), CaseName);

TEST(RegressionCorpusFiles, EveryFileInCasesIsACase) {
  std::vector<std::string> others;
  for (const auto& entry : fs::directory_iterator(kCorpus / "cases")) {
    if (entry.path().extension() != ".case") {
      others.push_back(entry.path().filename().string());
    }
  }
  EXPECT_TRUE(others.empty()) << "files in tests/regression/cases without "
                                 "the .case extension are not run: "
                              << ::testing::PrintToString(others);
  EXPECT_GE(AllCases().size(), 10u);
}

}  // namespace
}  // namespace macrocal
