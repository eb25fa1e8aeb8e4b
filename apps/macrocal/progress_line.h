// The progress line of long runs on stderr: "macrocal: reading 45% 3.1 s".
//
// A ProgressSink (core/include/macrocal/progress.h) that the commands hand
// to their library request. On a terminal the line is redrawn in place
// ('\r') and ended with a newline when the command finishes; elsewhere
// (with --progress) every update that is drawn is a line of its own.
// Updates are drawn at most a few times per second, and always when the
// stage changes. Off with --quiet; off when stderr is not a terminal
// unless --progress is given. (--quiet silences the progress only: errors,
// warnings and notes are still shown.)
#ifndef MACROCAL_APPS_PROGRESS_LINE_H_
#define MACROCAL_APPS_PROGRESS_LINE_H_

#include <CLI/CLI.hpp>
#include <chrono>
#include <memory>
#include <ostream>
#include <string>
#include <string_view>

#include "macrocal/progress.h"

namespace macrocal::cli {

class ProgressLine : public ProgressSink {
 public:
  // `terminal`: redraw in place; `min_interval`: between two drawings of
  // the same stage.
  ProgressLine(std::ostream* out, bool terminal,
               std::chrono::milliseconds min_interval);
  ~ProgressLine() override;  // ends the line on a terminal

  void Update(std::string_view stage, double fraction) override;

 private:
  void Draw(double seconds);

  std::ostream* out_;
  bool terminal_;
  std::chrono::milliseconds min_interval_;
  std::chrono::steady_clock::time_point start_;
  std::chrono::steady_clock::time_point last_draw_;
  std::string stage_;
  double fraction_ = 0;
  bool drawn_ = false;    // something is on the current line (terminal)
  bool pending_ = false;  // an update not drawn yet
  size_t width_ = 0;      // of the last line drawn (terminal)
};

// --progress and --quiet of a command.
struct ProgressFlags {
  bool progress = false;
  bool quiet = false;

  void Add(CLI::App* cmd);
  // The sink the flags and stderr ask for, or null (no progress).
  std::unique_ptr<ProgressLine> MakeSink() const;
};

}  // namespace macrocal::cli

#endif  // MACROCAL_APPS_PROGRESS_LINE_H_
