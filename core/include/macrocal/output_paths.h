// Output paths that would destroy an input of the same command, or another
// of its outputs.
//
// A command lists its inputs and its outputs as {role, path}. `role` is how
// the path is named in messages and comes from the caller (the CLI passes its
// flag, e.g. "-o" or "--params", or "input" for the positional argument; the
// core names no flags). An empty path is an option that was not given and is
// skipped. "-" is standard input among the inputs and standard output among
// the outputs; it is compared through the descriptor (fstat of 0 or 1), so
// `< obs.csv` or `> obs.csv` count as that file.
//
// CheckOutputPaths refuses with kInvalidArgument, naming both paths and both
// roles, when
//  - an output is the same file as an input: the same st_dev and st_ino by
//    stat(2), which follows symbolic links, so a symbolic link or a hard
//    link to the input is caught;
//  - two outputs are the same file: the same st_dev and st_ino when both
//    exist, otherwise the same weakly-canonical path once the symbolic links
//    of the last component are followed (a dangling link names the file it
//    would create);
//  - two outputs are both "-" (standard output), unless the caller allows
//    it.
// Only regular files and not-yet-existing outputs can clash: an existing
// output that is not a regular file (/dev/null, a FIFO, a terminal) is
// written in place and never replaced (atomic_file.h). Paths that cannot be
// examined (a missing input, a directory without search permission) are left
// to the reader or writer, which report them.
#ifndef MACROCAL_OUTPUT_PATHS_H_
#define MACROCAL_OUTPUT_PATHS_H_

#include <string>
#include <vector>

#include "macrocal/status.h"

namespace macrocal {

struct RolePath {
  std::string role;  // e.g. "-o", "--params", "input"
  std::string path;  // as given; "-": standard input / output; "": not given
};

struct OutputCheckOptions {
  // Two outputs may both be "-" (they are written one after the other).
  bool allow_shared_stdout = false;
};

// See the header comment. Examines the paths only; writes nothing.
Status CheckOutputPaths(const std::vector<RolePath>& inputs,
                        const std::vector<RolePath>& outputs,
                        const OutputCheckOptions& options = {});

// `path` with the symbolic links of its last component followed, link by
// link, as far as they go: the file a write to `path` lands in. A path that
// is not a symbolic link is returned as it is; a dangling link gives the
// missing file it points to. kIoError after 40 links (a loop) or when a link
// cannot be read.
Result<std::string> FollowSymlinks(const std::string& path);

}  // namespace macrocal

#endif  // MACROCAL_OUTPUT_PATHS_H_
