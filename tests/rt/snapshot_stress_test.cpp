// Stress tests of the lock-free exchanges, run in every build and under TSan in CI: a writer
// publishes snapshots as fast as the reader takes them, and the fast thread's tick records go
// through the ring the runtime uses; every snapshot and record carries a checksum the reader
// verifies, so a torn read would show. Threads start on a barrier.
#include <gtest/gtest.h>

#include <array>
#include <atomic>
#include <bit>
#include <cstdint>
#include <latch>
#include <memory>
#include <optional>
#include <thread>

#include "ehlc/control/compensation.h"
#include "ehlc/control/signals.h"
#include "ehlc/rt/config.h"
#include "ehlc/rt/record.h"
#include "ehlc/rt/snapshot_buffer.h"
#include "ehlc/rt/spsc_ring.h"

namespace ehlc::rt {
namespace {

// TSan checks every access's ordering and needs no long run to see a race (under it the 200 000
// of ASan took 57 s of CI's 20 minutes); the release run is the one that looks for rare
// interleavings.
#if defined(__SANITIZE_THREAD__)
constexpr std::uint64_t kPublishes = 40'000;
#elif defined(EHLC_SANITIZED)
constexpr std::uint64_t kPublishes = 200'000;
#else
constexpr std::uint64_t kPublishes = 600'000;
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

// Hundreds of thousands of checksummed publishes between two threads: none torn, none skipped.
template <std::size_t Slots>
void stress_publishes() {
  SnapshotBuffer<Payload, Slots> buffer(Payload{});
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

TEST(SnapshotBufferStress, HundredsOfThousandsOfPublishesNeverTearAndNeverSkip) { stress_publishes<2>(); }

TEST(SnapshotBufferStress, TheRuntimesQueueOfSnapshotsNeverTearsAndNeverSkips) { stress_publishes<kSnapshotSlots>(); }

// The queue lets the writer run Slots - 1 snapshots ahead of the reader without waiting; the
// next one waits (here: times out) until the reader takes one, and the reader gets them in order.
TEST(SnapshotBuffer, TheWriterRunsUpToSlotsMinusOneAheadAndTheReaderTakesThemInOrder) {
  SnapshotBuffer<Payload, kSnapshotSlots> buffer(Payload{});
  for (std::uint64_t seq = 1; seq < kSnapshotSlots; ++seq) {
    Payload* slot = buffer.write_slot(std::chrono::nanoseconds(0));
    ASSERT_NE(slot, nullptr) << "publish " << seq << " waited";
    slot->fill(seq);
    ASSERT_TRUE(buffer.publish());
  }
  EXPECT_EQ(buffer.write_slot(std::chrono::milliseconds(1)), nullptr) << "a slot the reader holds was handed out";
  EXPECT_EQ(buffer.current_from_rt().sequence, 0U);
  for (std::uint64_t seq = 1; seq < kSnapshotSlots; ++seq) {
    ASSERT_NE(buffer.peek_from_rt(), nullptr);
    EXPECT_EQ(buffer.peek_from_rt()->sequence, seq);
    const Payload& p = buffer.take_from_rt();
    EXPECT_EQ(p.sequence, seq);
    EXPECT_TRUE(p.intact());
    if (seq == 1) {  // the reader left slot 0: the writer may fill it again
      Payload* slot = buffer.write_slot(std::chrono::nanoseconds(0));
      ASSERT_NE(slot, nullptr);
      slot->fill(kSnapshotSlots);
      ASSERT_TRUE(buffer.publish());
    }
  }
  EXPECT_EQ(buffer.take_from_rt().sequence, kSnapshotSlots);
  EXPECT_EQ(buffer.peek_from_rt(), nullptr);
  EXPECT_EQ(buffer.take_from_rt().sequence, kSnapshotSlots) << "nothing new: the reader stays";
}

// The record the fast thread hands to the learner and to telemetry, as the runtime's rings hold
// it (detail/threaded_channels.h), every field a different function of the tick and
// model_version the checksum of the others, so a record torn between two writes of a slot shows.
using RingRecord = TickRecord<control::CompensationSample>;
using RecordRing = SpscRing<RingRecord, kRingCapacity>;
static_assert(sizeof(RingRecord) > 64, "a record spans cache lines, so a torn copy can happen");

std::uint64_t checksum(const RingRecord& r) {
  const control::CompensationSample& s = r.sample;
  std::uint64_t sum = 0xcbf29ce484222325ULL;
  const auto mix = [&sum](std::uint64_t v) { sum = (sum ^ v) * 0x100000001b3ULL; };
  mix(r.tick);
  mix(std::bit_cast<std::uint64_t>(r.command.omega_ref_rad_s));
  mix(static_cast<std::uint64_t>(r.command.mode));
  for (const double v : {s.y_ref_m, s.y_cmd_m, s.y_m, s.v_m_s, s.omega_rad_s, s.load_pressure_pa, s.omega_p_rad_s,
                         s.omega_comp_rad_s, s.omega_ref_rad_s, s.null_weight, s.v_asked_m_s}) {
    mix(std::bit_cast<std::uint64_t>(v));
  }
  return sum;
}

RingRecord ring_record(std::uint64_t tick) {
  const auto field = [tick](int k) { return static_cast<double>(tick) * 0.001 + k; };
  RingRecord r;
  r.tick = tick;
  r.command = {field(0), static_cast<control::CommandMode>(tick % 3)};
  r.sample = {field(1), field(2), field(3), field(4),  field(5), field(6),
              field(7), field(8), field(9), field(10), field(11)};
  r.model_version = checksum(r);
  return r;
}

TEST(SpscRingStress, EveryRecordArrivesOnceInOrderAndWhole) {
  constexpr std::uint64_t kRecords = kPublishes;
  static_assert(kRecords > kRingCapacity, "the producer must meet a full ring");
  const auto ring = std::make_unique<RecordRing>();  // 1.8 MB: not on the stack
  std::latch start(2);
  // The consumer starts only once the producer has met a full ring: the full ring is always
  // exercised, then both run freely. Neither yields on its hot path: the producer retries a
  // full ring at once, so a slot is rewritten the moment the consumer frees it, which is what a
  // read torn by that write needs in order to show (the test takes about a second).
  std::atomic<bool> met_full{false};
  std::atomic<bool> produced{false};
  std::uint64_t refused_pushes = 0;
  std::uint64_t received = 0;
  std::uint64_t out_of_order = 0;
  std::uint64_t torn = 0;
  std::uint64_t next = 0;
  std::thread consumer([&] {
    start.arrive_and_wait();
    // acquire: pairs with the producer's release stores of the flags (the ring orders the
    // records itself).
    while (!met_full.load(std::memory_order_acquire) && !produced.load(std::memory_order_acquire)) {
      std::this_thread::yield();
    }
    for (;;) {
      const bool done = produced.load(std::memory_order_acquire);  // before the pop: empty after it is the end
      if (const std::optional<RingRecord> r = ring->try_pop()) {
        if (r->model_version != checksum(*r)) ++torn;
        if (r->tick != next) ++out_of_order;
        next = r->tick + 1;
        ++received;
        continue;
      }
      if (done) break;
    }
  });
  std::thread producer([&] {
    start.arrive_and_wait();
    // Every other record written in its slot (try_claim, publish: as the fast loop writes its
    // record), the others copied in (try_push).
    for (std::uint64_t tick = 0; tick < kRecords;) {
      if (tick % 2 == 0) {
        if (RingRecord* slot = ring->try_claim()) {
          *slot = ring_record(tick);
          ring->publish();
          ++tick;
          continue;
        }
      } else if (ring->try_push(ring_record(tick))) {
        ++tick;
        continue;
      }
      ++refused_pushes;
      met_full.store(true, std::memory_order_release);
    }
    produced.store(true, std::memory_order_release);  // release: every push before it
  });
  producer.join();
  consumer.join();
  EXPECT_EQ(torn, 0U);
  EXPECT_EQ(out_of_order, 0U);
  EXPECT_EQ(received, kRecords);
  EXPECT_EQ(next, kRecords);
  EXPECT_GE(refused_pushes, 1U);  // the full ring refused pushes, and never blocked
  EXPECT_EQ(ring->overflows(), refused_pushes);
}

}  // namespace
}  // namespace ehlc::rt
