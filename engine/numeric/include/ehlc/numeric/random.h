// Seeded pseudo-random numbers with a fixed algorithm, so that every seeded operation of the
// engine (perturbation, generated data sets, sensor noise) gives the same numbers on every
// platform and standard library: xoshiro256** seeded through SplitMix64 (Blackman and Vigna).
// The standard distributions are implementation-defined, so the conversions live here too.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <numbers>

namespace ehlc::numeric {

class Random {
 public:
  explicit Random(std::uint64_t seed) noexcept {
    std::uint64_t z = seed;
    for (auto& s : state_) s = splitmix64(z);
  }

  /// Next 64 random bits.
  std::uint64_t next() noexcept {
    const std::uint64_t result = rotl(state_[1] * 5U, 7) * 9U;
    const std::uint64_t t = state_[1] << 17U;
    state_[2] ^= state_[0];
    state_[3] ^= state_[1];
    state_[1] ^= state_[2];
    state_[0] ^= state_[3];
    state_[2] ^= t;
    state_[3] = rotl(state_[3], 45);
    return result;
  }

  /// Uniform in [0, 1), 53 random bits.
  double uniform() noexcept { return static_cast<double>(next() >> 11U) * 0x1.0p-53; }

  /// Uniform in [lo, hi).
  double uniform(double lo, double hi) noexcept { return lo + (hi - lo) * uniform(); }

  /// Uniform integer in [0, n), n > 0, without modulo bias (rejection).
  std::uint64_t below(std::uint64_t n) noexcept {
    const std::uint64_t limit = -n % n;  // 2^64 mod n: reject the first `limit` values
    for (;;) {
      const std::uint64_t r = next();
      if (r >= limit) return r % n;
    }
  }

  /// Standard normal, Box-Muller (one value per call; the pair's second value is discarded
  /// so that the stream position does not depend on call history).
  double normal() noexcept {
    const double u1 = 1.0 - uniform();  // (0, 1]
    const double u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
  }

 private:
  static std::uint64_t rotl(std::uint64_t x, unsigned k) noexcept { return (x << k) | (x >> (64U - k)); }
  static std::uint64_t splitmix64(std::uint64_t& z) noexcept {
    z += 0x9e3779b97f4a7c15ULL;
    std::uint64_t r = z;
    r = (r ^ (r >> 30U)) * 0xbf58476d1ce4e5b9ULL;
    r = (r ^ (r >> 27U)) * 0x94d049bb133111ebULL;
    return r ^ (r >> 31U);
  }

  std::array<std::uint64_t, 4> state_{};
};

}  // namespace ehlc::numeric
