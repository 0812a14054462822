// Stress tests of the lock-free exchanges, run in every build and under TSan in CI: a writer
// publishes snapshots as fast as the reader takes them; every snapshot carries a checksum the
// reader verifies, so a torn read would show. Threads start on a barrier.
#include <gtest/gtest.h>

#include <array>
#include <atomic>
#include <cstdint>
#include <latch>
#include <thread>

#include "ehlc/rt/snapshot_buffer.h"
#include "ehlc/rt/spsc_ring.h"

namespace ehlc::rt {
namespace {

#if defined(EHLC_SANITIZED)
constexpr std::uint64_t kPublishes = 200'000;
#else
constexpr std::uint64_t kPublishes = 2'000'000;
#endif

struct Payload {
  std::uint64_t sequence = 0;
  std::array<std::uint64_t, 30> words{};
  std::uint64_t checksum = 0;

  void fill(std::uint64_t seq) {
    sequence = seq;
    std::uint64_t sum = seq;
    for (std::size_t i = 0; i < words.size(); ++i) {
      words[i] = seq * 0x9e3779b97f4a7c15ULL + i;
      sum = sum * 31 + words[i];
    }
    checksum = sum;
  }
  [[nodiscard]] bool intact() const {
    std::uint64_t sum = sequence;
    for (const std::uint64_t w : words) sum = sum * 31 + w;
    return sum == checksum;
  }
};

TEST(SnapshotBufferStress, MillionsOfPublishesNeverTearAndNeverSkip) {
  SnapshotBuffer<Payload> buffer(Payload{});
  std::latch start(2);
  std::atomic<bool> done{false};
  std::uint64_t torn = 0;
  std::uint64_t skipped = 0;
  std::uint64_t seen = 0;
  std::thread reader([&] {
    start.arrive_and_wait();
    std::uint64_t last = 0;
    while (!done.load(std::memory_order_acquire) || buffer.peek_from_rt() != nullptr) {
      const Payload& p = buffer.take_from_rt();
      if (!p.intact()) ++torn;
      if (p.sequence != last) {
        if (p.sequence != last + 1) ++skipped;
        last = p.sequence;
        ++seen;
      } else {
        std::this_thread::yield();  // nothing new: let the writer run if it shares our core
      }
    }
  });
  std::thread writer([&] {
    start.arrive_and_wait();
    for (std::uint64_t seq = 1; seq <= kPublishes; ++seq) {
      Payload* slot = nullptr;
      while ((slot = buffer.write_slot(std::chrono::seconds(10))) == nullptr) {
      }
      slot->fill(seq);
      buffer.publish();
    }
    done.store(true, std::memory_order_release);
  });
  writer.join();
  reader.join();
  EXPECT_EQ(torn, 0U);
  EXPECT_EQ(skipped, 0U);
  EXPECT_EQ(seen, kPublishes);
  EXPECT_EQ(buffer.published(), kPublishes);
}

TEST(SpscRingStress, EveryElementArrivesOnceInOrder) {
  SpscRing<std::uint64_t, 1024> ring;
  std::latch start(2);
  constexpr std::uint64_t kCount = kPublishes * 2;
  std::uint64_t out_of_order = 0;
  std::thread consumer([&] {
    start.arrive_and_wait();
    std::uint64_t expected = 0;
    while (expected < kCount) {
      if (const auto v = ring.try_pop()) {
        if (*v != expected) ++out_of_order;
        expected = *v + 1;
      }
    }
  });
  std::thread producer([&] {
    start.arrive_and_wait();
    for (std::uint64_t i = 0; i < kCount;) {
      if (ring.try_push(i)) ++i;
    }
  });
  producer.join();
  consumer.join();
  EXPECT_EQ(out_of_order, 0U);
  EXPECT_GT(ring.overflows(), 0U);  // full rings were met and counted, never blocked on
}

}  // namespace
}  // namespace ehlc::rt
