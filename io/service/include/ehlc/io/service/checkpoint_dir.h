// The service's checkpoints (service.h): a folder of numbered models with their sidecars
// (io/files/checkpoint.h), checkpoint-NNNNNN.ehlc and .ehlc.json, one per segment, the number
// going on across restarts; the last N kept, the oldest removed.
//
// At start the service resumes from the newest one that
//   - reads (its CRC-32 checks: fuzzy::load_rule_base),
//   - has a sidecar of that save (its record's CRC is the model's),
//   - was saved by the same service: the sidecar's run is "<scenario>/<run> plant <hash>", the
//     served run's and its plant's parameter hash (a model learnt for another plant only with
//     ServiceOptions::any_plant),
//   - fits the run's law (check_resumed_model);
// and says which it took and why it refused any newer one.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "ehlc/control/compensation.h"
#include "ehlc/fuzzy/rule_base.h"

namespace ehlc::io::service {

/// "<scenario>/<run> plant <16 hex digits>": the run string a service's checkpoints carry.
std::string checkpoint_identity(const std::string& run, std::uint64_t parameter_hash);

/// A checkpoint the service resumes from.
struct Resumed {
  std::filesystem::path path;
  fuzzy::RuleBase model;
  std::uint64_t total_version = 0;
};

class CheckpointDir {
 public:
  /// Creates `dir` if need be (throws std::runtime_error naming it when it cannot).
  CheckpointDir(std::filesystem::path dir, std::size_t keep);

  /// The checkpoints there, oldest first (by number).
  [[nodiscard]] std::vector<std::filesystem::path> list() const;
  /// The newest that the service may resume from (above), or none; says on `out` which it
  /// took and why it refused the others it tried.
  std::optional<Resumed> newest_usable(const std::string& identity, const fuzzy::RuleBase& expected,
                                       const control::CompensationLaw& law, bool any_plant, std::ostream& out) const;
  /// Checkpoint `n` (an operator's revert, `ehlc axis revert --checkpoint N`), with the same
  /// checks, or none (said why).
  std::optional<Resumed> numbered(std::uint64_t n, const std::string& identity, const fuzzy::RuleBase& expected,
                                  const control::CompensationLaw& law, bool any_plant, std::ostream& out) const;
  [[nodiscard]] std::filesystem::path path_of(std::uint64_t n) const;
  /// The path of the next checkpoint: one past the highest number there.
  [[nodiscard]] std::filesystem::path next_path() const;
  /// Removes all but the newest `keep` checkpoints (and their sidecars); says each on `out`.
  void prune(std::ostream& out) const;

  [[nodiscard]] const std::filesystem::path& dir() const noexcept { return dir_; }

 private:
  std::optional<Resumed> usable(const std::filesystem::path& path, const std::string& identity,
                                const fuzzy::RuleBase& expected, const control::CompensationLaw& law, bool any_plant,
                                std::ostream& out) const;

  std::filesystem::path dir_;
  std::size_t keep_;
};

}  // namespace ehlc::io::service
