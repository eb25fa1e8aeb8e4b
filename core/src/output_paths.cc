#include "macrocal/output_paths.h"

#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <optional>
#include <system_error>

namespace macrocal {
namespace {

constexpr int kMaxSymlinks = 40;  // as the kernel's ELOOP limit

// What a path denotes, as far as clashes go.
struct Identity {
  bool exists = false;   // stat(2) succeeded
  bool regular = false;  // a regular file
  dev_t device = 0;
  ino_t inode = 0;
  std::string canonical;  // outputs that do not exist: where they would go
};

std::optional<Identity> FromStat(int result, const struct stat& info) {
  if (result != 0) return std::nullopt;
  Identity id;
  id.exists = true;
  id.regular = S_ISREG(info.st_mode);
  id.device = info.st_dev;
  id.inode = info.st_ino;
  return id;
}

// The weakly-canonical absolute form of the file a write to `path` would
// create (weakly_canonical leaves a relative path relative when no prefix of
// it exists).
std::string WhereItWouldGo(const std::string& path) {
  Result<std::string> target = FollowSymlinks(path);
  std::error_code error;
  const std::filesystem::path p =
      std::filesystem::absolute(target.ok() ? *target : path, error);
  if (error) return std::filesystem::path(path).lexically_normal().string();
  std::filesystem::path canonical = std::filesystem::weakly_canonical(p, error);
  if (error) canonical = p.lexically_normal();
  return canonical.string();
}

// stdin_or_stdout: the descriptor "-" stands for.
std::optional<Identity> Identify(const std::string& path, int stdin_or_stdout,
                                 bool is_output) {
  struct stat info {};
  if (path == "-") return FromStat(::fstat(stdin_or_stdout, &info), info);
  if (std::optional<Identity> id = FromStat(::stat(path.c_str(), &info), info))
    return id;
  if (!is_output || errno != ENOENT) return std::nullopt;
  Identity id;
  id.canonical = WhereItWouldGo(path);
  return id;
}

bool SameFile(const Identity& a, const Identity& b) {
  if (a.exists != b.exists) return false;
  if (!a.exists) return a.canonical == b.canonical;
  return a.regular && b.regular && a.device == b.device && a.inode == b.inode;
}

std::string Describe(const RolePath& p, bool is_output) {
  if (p.path == "-") {
    return p.role + (is_output ? " (standard output)" : " (standard input)");
  }
  return p.role + " '" + p.path + "'";
}

// Why two differently spelled paths are one file, for the message.
std::string HowTheyMeet(const RolePath& a, const RolePath& b) {
  if (a.path == b.path || a.path == "-" || b.path == "-") return "";
  std::error_code error_a, error_b;
  const auto canonical_a = std::filesystem::canonical(a.path, error_a);
  const auto canonical_b = std::filesystem::canonical(b.path, error_b);
  if (!error_a && !error_b && canonical_a == canonical_b) {
    return " (both resolve to '" + canonical_a.string() + "')";
  }
  if (!error_a && !error_b) return " (hard links to one file)";
  return " (both lead to '" + WhereItWouldGo(a.path) + "')";
}

}  // namespace

Result<std::string> FollowSymlinks(const std::string& path) {
  std::filesystem::path p(path);
  for (int links = 0;; ++links) {
    struct stat info {};
    if (::lstat(p.c_str(), &info) != 0 || !S_ISLNK(info.st_mode)) {
      return p.string();
    }
    if (links == kMaxSymlinks) {
      return Status(StatusCode::kIoError,
                    path + ": too many levels of symbolic links");
    }
    std::error_code error;
    const std::filesystem::path target =
        std::filesystem::read_symlink(p, error);
    if (error) {
      return Status(StatusCode::kIoError, path + ": cannot read the link '" +
                                              p.string() + "' (" +
                                              error.message() + ")");
    }
    p = target.is_absolute() ? target : p.parent_path() / target;
  }
}

Status CheckOutputPaths(const std::vector<RolePath>& inputs,
                        const std::vector<RolePath>& outputs,
                        const OutputCheckOptions& options) {
  std::vector<std::optional<Identity>> input_ids;
  for (const RolePath& in : inputs) {
    input_ids.push_back(in.path.empty() ? std::nullopt
                                        : Identify(in.path, STDIN_FILENO,
                                                   /*is_output=*/false));
  }
  // Standard input can be read once.
  for (size_t i = 0; i < inputs.size(); ++i) {
    for (size_t e = 0; e < i; ++e) {
      if (inputs[i].path == "-" && inputs[e].path == "-") {
        return InvalidArgument(Describe(inputs[e], false) + " and " +
                               Describe(inputs[i], false) +
                               " both read standard input ('-'), which can "
                               "be read only once; give one of them a file");
      }
    }
  }
  std::vector<std::optional<Identity>> output_ids;
  for (size_t o = 0; o < outputs.size(); ++o) {
    const RolePath& out = outputs[o];
    output_ids.push_back(out.path.empty() ? std::nullopt
                                          : Identify(out.path, STDOUT_FILENO,
                                                     /*is_output=*/true));
    const std::optional<Identity>& id = output_ids.back();
    if (!id) continue;
    for (size_t i = 0; i < inputs.size(); ++i) {
      if (!input_ids[i] || !input_ids[i]->exists || !id->exists ||
          !SameFile(*id, *input_ids[i])) {
        continue;
      }
      return InvalidArgument(Describe(out, true) + " and " +
                             Describe(inputs[i], false) + " are the same file" +
                             HowTheyMeet(out, inputs[i]) +
                             ": writing the output would destroy the input; "
                             "choose another output file");
    }
    for (size_t e = 0; e < o; ++e) {
      const RolePath& earlier = outputs[e];
      if (out.path == "-" && earlier.path == "-") {
        if (options.allow_shared_stdout) continue;
        return InvalidArgument(earlier.role + " and " + out.role +
                               " both write to standard output; give one "
                               "of them a file");
      }
      if (!output_ids[e] || !SameFile(*id, *output_ids[e])) continue;
      return InvalidArgument(Describe(earlier, true) + " and " +
                             Describe(out, true) + " are the same file" +
                             HowTheyMeet(earlier, out) +
                             ": one output would replace the other; choose "
                             "different files");
    }
  }
  return Status::Ok();
}

}  // namespace macrocal
