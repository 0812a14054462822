// Fuzz target for the rule-base reader: any byte string is either refused with
// RuleBaseFormatError, or accepted as a rule base that serializes back to exactly the same
// bytes and can be queried. Each input is tried twice: as it is, and with its size field and
// CRC-32 recomputed, so that mutations get past the checksum to the field-by-field validation.
// Built for libFuzzer (preset `fuzz`) and, everywhere else, run by replay_main.cpp over
// deterministic mutations of valid files.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <vector>

#include <zlib.h>

#include "ehlc/fuzzy/persistence.h"

namespace {

void check(const std::uint8_t* data, std::size_t size) {
  using namespace ehlc::fuzzy;
  const std::span<const std::byte> bytes(reinterpret_cast<const std::byte*>(data), size);
  try {
    const RuleBase rb = deserialize(bytes);
    const std::vector<std::byte> again = serialize(rb);
    if (again.size() != size || std::memcmp(again.data(), data, size) != 0) std::abort();  // not a faithful reader
    std::vector<double> x(rb.input_count());
    for (std::size_t j = 0; j < x.size(); ++j) x[j] = 0.5 * (rb.input(j).min() + rb.input(j).max());
    const Inference inf = rb.infer(x);
    if (inf.defined && !(inf.value == inf.value)) std::abort();  // a defined answer is a number
  } catch (const RuleBaseFormatError&) {
    // refused, as it should be
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  check(data, size);
  constexpr std::size_t kSizeField = 12;  // after the magic and the version
  if (size >= kSizeField + 8 + 4) {
    std::vector<std::uint8_t> fixed(data, data + size);
    const std::uint64_t total = size;
    std::memcpy(fixed.data() + kSizeField, &total, 8);
    const auto crc = static_cast<std::uint32_t>(crc32(0L, fixed.data(), static_cast<uInt>(size - 4)));
    std::memcpy(fixed.data() + size - 4, &crc, 4);
    check(fixed.data(), fixed.size());
  }
  return 0;
}
