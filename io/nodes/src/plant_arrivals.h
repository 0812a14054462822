// Private to io/nodes: when each command reached the plant node. In a real-time run a
// data-available listener on the command reader stamps every command as Cyclone's receive
// thread delivers it (Node::stamp_arrivals), before the node's loop, woken by its waitset, takes
// it; the loop takes the stamp with the command. The round trip ends there, at the delivery, as
// ddsperf's does (its pong is taken in a listener on the receive thread), and the command
// switches the pump at that instant; the loop's own wake-up after the delivery is measured
// beside it (the latency file's "loop_wake"). A command the loop takes before its listener ran
// (or any, stepped) has no stamp: it arrived when it was taken.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <optional>

namespace ehlc::io::plant_node {

class Arrivals {
 public:
  /// Before the listener is installed (no stamp is written concurrently): nothing stamped.
  void clear() noexcept {
    for (Slot& s : slots_) {
      s.version.store(0, std::memory_order_relaxed);
      s.writer.store(0, std::memory_order_relaxed);
      s.sequence.store(0, std::memory_order_relaxed);
      s.ns.store(0, std::memory_order_relaxed);
    }
  }

  /// On the receive thread. A slot being written by another receive thread at the same time
  /// is left to it: that command has no stamp.
  void stamp(std::uint64_t writer, std::uint64_t sequence, std::int64_t ns) noexcept {
    Slot& s = slots_[sequence % kSlots];
    std::uint32_t v = s.version.load(std::memory_order_relaxed);
    if ((v & 1U) != 0 || !s.version.compare_exchange_strong(v, v + 1, std::memory_order_acq_rel)) return;
    // Release stores, no fence (TSan has none): a reader that sees any of them sees the odd
    // version after them, and drops what it read.
    s.writer.store(writer, std::memory_order_release);
    s.sequence.store(sequence, std::memory_order_release);
    s.ns.store(ns, std::memory_order_release);
    s.version.store(v + 2, std::memory_order_release);
  }

  /// On the loop: the delivery of this writer's command `sequence`, if it was stamped (and not
  /// overwritten since, kSlots commands later).
  [[nodiscard]] std::optional<std::int64_t> find(std::uint64_t writer, std::uint64_t sequence) const noexcept {
    const Slot& s = slots_[sequence % kSlots];
    const std::uint32_t before = s.version.load(std::memory_order_acquire);
    if ((before & 1U) != 0) return std::nullopt;
    // Acquire loads: the version's second read cannot move before them.
    const std::uint64_t w = s.writer.load(std::memory_order_acquire);
    const std::uint64_t q = s.sequence.load(std::memory_order_acquire);
    const std::int64_t ns = s.ns.load(std::memory_order_acquire);
    if (s.version.load(std::memory_order_acquire) != before || before == 0 || w != writer || q != sequence) {
      return std::nullopt;
    }
    return ns;
  }

 private:
  static constexpr std::size_t kSlots = 64;
  struct Slot {
    std::atomic<std::uint32_t> version{0};  ///< odd while written
    std::atomic<std::uint64_t> writer{0};
    std::atomic<std::uint64_t> sequence{0};
    std::atomic<std::int64_t> ns{0};
  };
  std::array<Slot, kSlots> slots_{};
};

}  // namespace ehlc::io::plant_node
