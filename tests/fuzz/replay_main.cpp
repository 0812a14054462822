// Runs a fuzz target without libFuzzer: the seed inputs and a fixed number of deterministic
// mutations of them (bit flips, byte changes, truncations, insertions, splices of two seeds),
// so the parsers meet malformed input in every build, and under ASan+UBSan in the asan preset.
//
// Usage: <target>_replay SEED_FILE... [--mutations N]
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "ehlc/numeric/random.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace {

using Bytes = std::vector<std::uint8_t>;

Bytes mutate(const std::vector<Bytes>& seeds, ehlc::numeric::Random& rng) {
  Bytes b = seeds[rng.below(seeds.size())];
  const auto edits = 1 + rng.below(4);
  for (std::uint64_t e = 0; e < edits; ++e) {
    const std::size_t at = b.empty() ? 0 : static_cast<std::size_t>(rng.below(b.size()));
    switch (rng.below(6)) {
      case 0:
        if (!b.empty()) b[at] ^= static_cast<std::uint8_t>(1U << rng.below(8));
        break;
      case 1:
        if (!b.empty()) b[at] = static_cast<std::uint8_t>(rng.next());
        break;
      case 2: b.resize(at); break;
      case 3: b.insert(b.begin() + static_cast<std::ptrdiff_t>(at), static_cast<std::uint8_t>(rng.next())); break;
      case 4: {  // interesting values in 4 bytes: 0, all ones, large
        const std::uint32_t values[] = {0U, 0xffffffffU, 0x7fffffffU, 256U, 6U};
        const std::uint32_t v = values[rng.below(5)];
        for (std::size_t i = 0; i < 4 && at + i < b.size(); ++i) b[at + i] = static_cast<std::uint8_t>(v >> (8 * i));
        break;
      }
      default: {  // splice with another seed
        const Bytes& other = seeds[rng.below(seeds.size())];
        const std::size_t from = other.empty() ? 0 : static_cast<std::size_t>(rng.below(other.size()));
        b.resize(at);
        b.insert(b.end(), other.begin() + static_cast<std::ptrdiff_t>(from), other.end());
        break;
      }
    }
  }
  return b;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<Bytes> seeds;
  long mutations = 20000;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--mutations") == 0 && i + 1 < argc) {
      mutations = std::strtol(argv[++i], nullptr, 10);
      continue;
    }
    std::ifstream in(argv[i], std::ios::binary);
    if (!in) {
      std::fprintf(stderr, "cannot read seed %s\n", argv[i]);
      return 2;
    }
    seeds.emplace_back(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  if (seeds.empty()) {
    std::fprintf(stderr, "usage: %s SEED_FILE... [--mutations N]\n", argv[0]);
    return 2;
  }
  for (const Bytes& s : seeds) LLVMFuzzerTestOneInput(s.data(), s.size());
  ehlc::numeric::Random rng(12345);
  for (long i = 0; i < mutations; ++i) {
    const Bytes b = mutate(seeds, rng);
    LLVMFuzzerTestOneInput(b.data(), b.size());
  }
  std::printf("%zu seeds and %ld mutations: no crash, every input refused cleanly or read faithfully\n", seeds.size(),
              mutations);
  return 0;
}
