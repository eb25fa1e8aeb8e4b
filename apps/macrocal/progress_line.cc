#include "progress_line.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>

namespace macrocal::cli {

ProgressLine::ProgressLine(std::ostream* out, bool terminal,
                           std::chrono::milliseconds min_interval)
    : out_(out),
      terminal_(terminal),
      min_interval_(min_interval),
      start_(std::chrono::steady_clock::now()),
      last_draw_(start_) {}

ProgressLine::~ProgressLine() {
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_)
          .count();
  if (pending_) Draw(seconds);
  if (terminal_ && drawn_) {
    *out_ << "\n";
    out_->flush();
  }
}

void ProgressLine::Update(std::string_view stage, double fraction) {
  const auto now = std::chrono::steady_clock::now();
  const double seconds = std::chrono::duration<double>(now - start_).count();
  const double clamped =
      std::isfinite(fraction) ? std::clamp(fraction, 0.0, 1.0) : 0.0;
  if (stage != stage_) {
    // The last state of the stage that ends, then the new stage at once.
    if (pending_) Draw(seconds);
    stage_ = stage;
    fraction_ = clamped;
    last_draw_ = now;
    Draw(seconds);
    return;
  }
  fraction_ = clamped;
  pending_ = true;
  if (now - last_draw_ >= min_interval_) {
    last_draw_ = now;
    Draw(seconds);
  }
}

void ProgressLine::Draw(double seconds) {
  char text[160];
  std::snprintf(text, sizeof text, "macrocal: %.40s %d%% %.1f s",
                stage_.c_str(), static_cast<int>(fraction_ * 100.0), seconds);
  const std::string line(text);
  if (terminal_) {
    // Redraw in place, blanking what a longer earlier line left.
    *out_ << "\r" << line;
    if (line.size() < width_) *out_ << std::string(width_ - line.size(), ' ');
    width_ = line.size();
    drawn_ = true;
  } else {
    *out_ << line << "\n";
  }
  out_->flush();
  pending_ = false;
}

void ProgressFlags::Add(CLI::App* cmd) {
  cmd->add_flag("--progress", progress,
                "show progress on stderr (stage, percent, elapsed) even when "
                "stderr is not a terminal");
  cmd->add_flag("--quiet", quiet, "no progress on stderr");
}

std::unique_ptr<ProgressLine> ProgressFlags::MakeSink() const {
  if (quiet) return nullptr;
  const bool terminal = ::isatty(STDERR_FILENO) == 1;
  if (!terminal && !progress) return nullptr;
  return std::make_unique<ProgressLine>(&std::cerr, terminal,
                                        std::chrono::milliseconds(250));
}

}  // namespace macrocal::cli
