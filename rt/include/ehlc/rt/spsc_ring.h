// Bounded lock-free single-producer/single-consumer ring. The fast control thread pushes one
// sample per tick to the learner and to telemetry; a full ring drops the sample and counts
// it, it never blocks the producer.
//
// Thread ownership: try_push(), try_claim(), publish() and overflows() are producer-only; try_pop() is consumer-only.
// Capacity is a power of two, fixed at compile time, storage inline: no allocation after
// construction. Each side keeps a copy of the other's index and reads the shared one only when
// its copy says full (producer) or empty (consumer): most operations touch no line the other
// core writes.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <new>
#include <optional>
#include <type_traits>

#include "ehlc/rt/cache_line.h"

namespace ehlc::rt {

template <typename T, std::size_t Capacity>
class SpscRing {
  static_assert(Capacity >= 2 && (Capacity & (Capacity - 1)) == 0, "capacity must be a power of two");
  static_assert(std::is_trivially_copyable_v<T>, "elements are copied by value between threads");

 public:
  // [rt-begin] the fast thread is the producer
  /// Producer only. False (and the overflow counted) when the ring is full. Wait-free.
  bool try_push(const T& value) noexcept {
    const std::uint64_t head = head_.load(std::memory_order_relaxed);  // only the producer writes head_
    if (head - tail_cache_ == Capacity) {
      // acquire: pairs with the consumer's release store of tail_, so the slot it freed is
      // really free before we overwrite it.
      tail_cache_ = tail_.load(std::memory_order_acquire);
      if (head - tail_cache_ == Capacity) {
        overflows_.store(overflows_.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
        return false;
      }
    }
    slots_[head & (Capacity - 1)] = value;
    // release: publishes the slot's contents before the new head; pairs with the acquire
    // load of head_ in try_pop().
    head_.store(head + 1, std::memory_order_release);
    return true;
  }

  /// Producer only: the next free slot, to be written in place and handed on by publish(); null
  /// (and the overflow counted) when the ring is full. Wait-free. A value written just before
  /// try_push() copies it is loaded wider than it was stored, which the store buffer cannot
  /// forward: writing it in its slot saves that stall.
  T* try_claim() noexcept {
    const std::uint64_t head = head_.load(std::memory_order_relaxed);
    if (head - tail_cache_ == Capacity) {
      tail_cache_ = tail_.load(std::memory_order_acquire);  // as in try_push()
      if (head - tail_cache_ == Capacity) {
        overflows_.store(overflows_.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
        return nullptr;
      }
    }
    return &slots_[head & (Capacity - 1)];
  }
  /// Producer only, after a try_claim() that gave a slot: hands it on (release, as in try_push()).
  void publish() noexcept { head_.store(head_.load(std::memory_order_relaxed) + 1, std::memory_order_release); }
  // [rt-end]

  /// Consumer only. The oldest element, or nothing when empty. Wait-free.
  std::optional<T> try_pop() noexcept {
    const std::uint64_t tail = tail_.load(std::memory_order_relaxed);  // only the consumer writes tail_
    if (head_cache_ == tail) {
      // acquire: pairs with the producer's release store of head_, so the slot is fully written.
      head_cache_ = head_.load(std::memory_order_acquire);
      if (head_cache_ == tail) return std::nullopt;
    }
    T value = slots_[tail & (Capacity - 1)];
    // release: the slot has been read before the producer may reuse it; pairs with the
    // acquire load of tail_ in try_push().
    tail_.store(tail + 1, std::memory_order_release);
    return value;
  }

  /// Elements dropped because the ring was full (producer's count; relaxed read elsewhere).
  [[nodiscard]] std::uint64_t overflows() const noexcept { return overflows_.load(std::memory_order_relaxed); }
  /// The producer's count of the values it pushed (not those refused); the producer's only.
  [[nodiscard]] std::uint64_t pushed_by_producer() const noexcept { return head_.load(std::memory_order_relaxed); }

  static constexpr std::size_t capacity() noexcept { return Capacity; }

 private:
  // The producer's fields, the consumer's and the slots, kFalseSharingRange apart (cache_line.h).
  alignas(kFalseSharingRange) std::atomic<std::uint64_t> head_{0};
  std::uint64_t tail_cache_ = 0;  // the producer's copy of tail_
  std::atomic<std::uint64_t> overflows_{0};
  alignas(kFalseSharingRange) std::atomic<std::uint64_t> tail_{0};
  std::uint64_t head_cache_ = 0;  // the consumer's copy of head_
  alignas(kFalseSharingRange) std::array<T, Capacity> slots_{};
};

}  // namespace ehlc::rt
