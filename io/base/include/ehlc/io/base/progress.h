// Internal to the experiments: a progress bar on standard error, drawn only when it is a
// terminal, so that redirected output stays the same bytes.
#pragma once

#include <cstdint>
#include <string>

namespace ehlc::io::detail {

class Progress {
 public:
  Progress(std::string label, std::uint64_t total, double seconds, bool enabled);
  /// From the runtime's record sink (its telemetry thread): `done` of the total ticks recorded.
  void update(std::uint64_t done);
  /// After the run: clears the bar.
  void finish();

 private:
  std::string label_;
  std::uint64_t total_;
  double seconds_;
  bool enabled_;
  int shown_ = -1;
};

}  // namespace ehlc::io::detail
