// The experiments' progress bar (progress.h).
#include "ehlc/io/base/progress.h"

#include <unistd.h>

#include <cstdio>
#include <utility>

namespace ehlc::io::detail {

Progress::Progress(std::string label, std::uint64_t total, double seconds, bool enabled)
    : label_(std::move(label)), total_(total), seconds_(seconds), enabled_(enabled && isatty(STDERR_FILENO) == 1) {}

void Progress::update(std::uint64_t done) {
  if (!enabled_ || total_ == 0) return;
  const auto percent = static_cast<int>(100 * done / total_);
  if (percent == shown_) return;
  shown_ = percent;
  const int bar = percent * 30 / 100;
  std::fprintf(stderr, "\r  %-28s [%.*s%*s] %3d %%  %6.1f / %.1f s", label_.c_str(), bar,
               "##############################", 30 - bar, "", percent,
               seconds_ * static_cast<double>(done) / static_cast<double>(total_), seconds_);
  std::fflush(stderr);
}

void Progress::finish() {
  if (enabled_ && shown_ >= 0) std::fprintf(stderr, "\r%*s\r", 80, "");
}

}  // namespace ehlc::io::detail
