// Lock-free snapshot exchange through which the slow learner hands rule-base snapshots to the
// fast control thread, in order: a single-producer/single-consumer queue of Slots preallocated
// snapshots (Slots = 2 is the double buffer).
//
// The reader holds one slot, the snapshot in use. The writer fills a slot that is neither the
// reader's nor published and not yet taken, then publishes it (a sequence number: snapshot s
// lives in slot s % Slots). The reader takes the published snapshots one at a time, in order,
// with take_from_rt(): it switches to the next slot and acknowledges its sequence number, which
// frees the slot it held. So the writer may run Slots - 1 snapshots ahead of the reader (a
// learner whose snapshots activate several batches after they are learnt does not wait), the
// reader never sees a slot being written, and no published snapshot is ever skipped. The reader
// may look at the next snapshot before taking it (peek_from_rt()): the writer does not touch a
// published slot until the reader has moved past it.
//
// Reader (the fast thread): peek_from_rt(), take_from_rt(), current_from_rt() are wait-free,
// allocation-free and make no system call. Writer (one thread): write_slot() may wait, with a
// timeout, for the reader to free a slot (a reader Slots - 1 snapshots behind, or stalled).
#pragma once

#include <array>
#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <thread>
#include <utility>

#include "ehlc/rt/cache_line.h"

namespace ehlc::rt {

template <typename T, std::size_t Slots = 2>
class SnapshotBuffer {
  static_assert(Slots >= 2, "the reader holds one slot and the writer fills another");

 public:
  /// Every slot starts as a copy of `initial`; the reader starts on slot 0 (sequence 0).
  explicit SnapshotBuffer(const T& initial) : slots_(filled(initial, std::make_index_sequence<Slots>{})) {}

  // ---- writer side (one thread) ----

  /// The slot to fill next, once the reader has freed it; nullptr if that does not happen within
  /// `timeout` (the reader Slots - 1 snapshots behind, or stalled). The slot stays the writer's
  /// until publish().
  T* write_slot(std::chrono::nanoseconds timeout) noexcept {
    const std::uint64_t next = published_seq_.load(std::memory_order_relaxed) + 1;  // only the writer writes it
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    // acquire: pairs with the reader's release store of ack_ in take_from_rt(); after it, the
    // reader has stopped reading the slot of sequence ack_ - 1, the one we may overwrite.
    // Slot next % Slots is free once the reader holds a later one: next - ack_ < Slots.
    for (int spins = 0; next - ack_.load(std::memory_order_acquire) >= Slots; ++spins) {
      if (std::chrono::steady_clock::now() >= deadline) return nullptr;
      // Back off: yield at first, then sleep, so a waiting writer does not keep a core busy.
      if (spins < 64) {
        std::this_thread::yield();
      } else {
        std::this_thread::sleep_for(std::chrono::microseconds(100));
      }
    }
    granted_ = true;
    return &slots_[index_of(next)];
  }

  /// Publishes the slot returned by write_slot(). False (nothing published) without a slot
  /// granted by write_slot(): publishing then could expose a slot the reader is using.
  bool publish() noexcept {
    if (!granted_) return false;
    granted_ = false;
    const std::uint64_t seq = published_seq_.load(std::memory_order_relaxed) + 1;
    // release: the slot's contents are visible before the new sequence number; pairs with the
    // acquire load in peek_from_rt() / take_from_rt().
    published_seq_.store(seq, std::memory_order_release);
    return true;
  }

  /// Publishes so far (writer's count).
  [[nodiscard]] std::uint64_t published() const noexcept { return published_seq_.load(std::memory_order_relaxed); }
  static constexpr std::size_t slots() noexcept { return Slots; }

  // ---- reader side (the fast thread) ----
  // [rt-begin] the fast thread's side of the exchange

  /// The next published snapshot the reader has not taken yet, or nullptr. Wait-free.
  [[nodiscard]] const T* peek_from_rt() const noexcept {
    // acquire: pairs with the release in publish(), so the slot's contents are complete.
    const std::uint64_t seq = published_seq_.load(std::memory_order_acquire);
    return seq == taken_seq_ ? nullptr : &slots_[index_of(taken_seq_ + 1)];
  }

  /// Switches to the next published snapshot, if there is one, and returns the current one.
  /// Wait-free: one atomic load and, on a switch, one atomic store.
  const T& take_from_rt() noexcept {
    const std::uint64_t seq = published_seq_.load(std::memory_order_acquire);  // pairs with publish()
    if (seq != taken_seq_) {
      ++taken_seq_;
      // release: every read of the previous slot happens before the writer may reuse it;
      // pairs with the acquire load in write_slot().
      ack_.store(taken_seq_, std::memory_order_release);
    }
    return slots_[index_of(taken_seq_)];
  }

  /// The snapshot the reader holds (the one last taken).
  [[nodiscard]] const T& current_from_rt() const noexcept { return slots_[index_of(taken_seq_)]; }
  [[nodiscard]] std::uint64_t taken_from_rt() const noexcept { return taken_seq_; }
  // [rt-end]

 private:
  static constexpr std::size_t index_of(std::uint64_t seq) noexcept { return static_cast<std::size_t>(seq % Slots); }
  template <std::size_t... I>
  static std::array<T, Slots> filled(const T& initial, std::index_sequence<I...> /*unused*/) {
    return {((void)I, initial)...};
  }

  // Each written by one side, kFalseSharingRange apart (cache_line.h).
  alignas(kFalseSharingRange) std::array<T, Slots> slots_;
  alignas(kFalseSharingRange) std::atomic<std::uint64_t> published_seq_{0};  // written by the writer
  bool granted_ = false;  // the writer's: a slot is being filled (beside its other field)
  alignas(kFalseSharingRange) std::atomic<std::uint64_t> ack_{0};  // written by the reader
  std::uint64_t taken_seq_ = 0;                                    // the reader's private copy
};

}  // namespace ehlc::rt
