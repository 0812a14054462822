// Lock-free double buffer through which the slow learner hands rule-base snapshots to the
// fast control thread.
//
// Two slots. The writer fills the slot the reader is not using, then publishes it (index and
// sequence number). The reader takes a published snapshot with take_from_rt(): it switches to
// that slot and acknowledges the sequence number. The writer reuses the other slot only after
// the reader has acknowledged the latest publish, so the reader never sees a slot being
// written, and no published snapshot is ever skipped. The reader may look at the published
// slot before taking it (peek_from_rt()), because the writer does not touch it until it has
// been taken.
//
// Reader (the fast thread): peek_from_rt(), take_from_rt(), current_from_rt() are wait-free,
// allocation-free and make no system call. Writer (one thread): write_slot() and publish() may
// wait, with a timeout, for the reader's acknowledgment.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <thread>
#include <utility>

namespace ehlc::rt {

template <typename T>
class SnapshotBuffer {
 public:
  /// Both slots start as copies of `initial`; the reader starts on slot 0 (sequence 0).
  explicit SnapshotBuffer(const T& initial) : slots_{initial, initial} {}

  // ---- writer side (one thread) ----

  /// The slot to fill next, once the reader has acknowledged the latest publish; nullptr if
  /// that does not happen within `timeout` (a snapshot the reader has not taken yet, or a
  /// stalled reader). The slot stays the writer's until publish().
  T* write_slot(std::chrono::nanoseconds timeout) noexcept {
    const std::uint64_t seq = published_seq_.load(std::memory_order_relaxed);  // only the writer writes it
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    // acquire: pairs with the reader's release store of ack_ in take_from_rt(); after it, the
    // reader has stopped reading the slot we are about to overwrite.
    for (int spins = 0; ack_.load(std::memory_order_acquire) != seq; ++spins) {
      if (std::chrono::steady_clock::now() >= deadline) return nullptr;
      // Back off: yield at first, then sleep, so a waiting writer does not keep a core busy.
      if (spins < 64) {
        std::this_thread::yield();
      } else {
        std::this_thread::sleep_for(std::chrono::microseconds(100));
      }
    }
    granted_ = true;
    return &slots_[1 - index_of(seq)];
  }

  /// Publishes the slot returned by write_slot(). False (nothing published) without a slot
  /// granted by write_slot(): publishing then would expose the slot the reader is using.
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

  // ---- reader side (the fast thread) ----
  // [rt-begin] the fast thread's side of the exchange

  /// The published snapshot the reader has not taken yet, or nullptr. Wait-free.
  [[nodiscard]] const T* peek_from_rt() const noexcept {
    // acquire: pairs with the release in publish(), so the slot's contents are complete.
    const std::uint64_t seq = published_seq_.load(std::memory_order_acquire);
    return seq == taken_seq_ ? nullptr : &slots_[index_of(seq)];
  }

  /// Switches to the latest published snapshot, if there is a new one, and returns the
  /// current one. Wait-free: one atomic load and, on a switch, one atomic store.
  const T& take_from_rt() noexcept {
    const std::uint64_t seq = published_seq_.load(std::memory_order_acquire);  // pairs with publish()
    if (seq != taken_seq_) {
      taken_seq_ = seq;
      // release: every read of the previous slot happens before the writer may reuse it;
      // pairs with the acquire load in write_slot().
      ack_.store(seq, std::memory_order_release);
    }
    return slots_[index_of(taken_seq_)];
  }

  /// The snapshot the reader holds (the one last taken).
  [[nodiscard]] const T& current_from_rt() const noexcept { return slots_[index_of(taken_seq_)]; }
  [[nodiscard]] std::uint64_t taken_from_rt() const noexcept { return taken_seq_; }
  // [rt-end]

 private:
  static constexpr std::size_t index_of(std::uint64_t seq) noexcept { return static_cast<std::size_t>(seq & 1U); }

  T slots_[2];
  alignas(64) std::atomic<std::uint64_t> published_seq_{0};  // written by the writer
  alignas(64) std::atomic<std::uint64_t> ack_{0};            // written by the reader
  alignas(64) std::uint64_t taken_seq_ = 0;                  // reader's private copy
  alignas(64) bool granted_ = false;                         // writer's: a slot is being filled
};

}  // namespace ehlc::rt
