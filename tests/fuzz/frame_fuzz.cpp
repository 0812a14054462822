// libFuzzer target for the plant boundary (frame_fuzz.h): the input's bytes choose the run (law,
// load, reference, learning schedule, how hostile) and then every frame; a zero byte, and the
// input's end, mean the rig's own frame. A failed check prints the tick and aborts, so libFuzzer
// keeps the input; ehlc_frame_fuzz_seeded FILE runs it again without libFuzzer.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <span>

#include "frame_fuzz.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  ehlc::fuzz::Choices choices(std::span<const std::uint8_t>(data, size));
  const ehlc::fuzz::RunOutcome o = ehlc::fuzz::fuzz_run(choices, ehlc::fuzz::kFuzzerMaxTicks);
  if (!o.failure.empty()) {
    std::fprintf(stderr, "frame fuzz FAILED at tick %llu (%s): %s\n", static_cast<unsigned long long>(o.failure_tick),
                 ehlc::fuzz::law_kind_name(o.setup.law), o.failure.c_str());
    std::abort();
  }
  return 0;
}
