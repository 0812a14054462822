// FNV-1a over the bits of every command's motor speed, tick by tick: two runs with the same
// hash wrote the same command stream (the determinism tests and tests/golden compare it).
#pragma once

#include <cstdint>
#include <cstring>

namespace ehlc::rt {

class CommandHash {
 public:
  // [rt-begin] one update per tick on the fast thread
  void add(double omega_ref_rad_s) noexcept {
    std::uint64_t bits = 0;
    std::memcpy(&bits, &omega_ref_rad_s, sizeof bits);
    for (int i = 0; i < 8; ++i) {
      hash_ ^= (bits >> (8 * i)) & 0xffU;
      hash_ *= 0x100000001b3ULL;
    }
  }
  // [rt-end]
  [[nodiscard]] std::uint64_t value() const noexcept { return hash_; }

 private:
  std::uint64_t hash_ = 0xcbf29ce484222325ULL;
};

}  // namespace ehlc::rt
