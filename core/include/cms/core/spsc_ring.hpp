// Fixed-capacity lock-free single-producer/single-consumer ring: the hand-off from
// the real-time loop to its log writer (never blocks, never allocates, no locks).
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <type_traits>

namespace cms::core {

//! One producer thread calls try_push(), one consumer thread calls try_pop();
//! either may call size_approx(). The storage lives inside the object, so a big
//! ring belongs in static storage or on the heap, allocated before the loop starts.
template <class T, std::size_t Capacity>
class SpscRing {
  static_assert(Capacity >= 2 && (Capacity & (Capacity - 1)) == 0, "capacity must be a power of two");
  // Copied in and out by assignment inside the cycle, which must neither allocate nor
  // throw: a type that owns memory has a destructor to free it, so a trivially
  // destructible one copies by plain stores (Eigen's fixed-size vectors are such types).
  static_assert(std::is_copy_assignable_v<T> && std::is_trivially_destructible_v<T>,
                "records are copied in and out by plain assignment and own no memory");
  static_assert(std::atomic<std::size_t>::is_always_lock_free, "a ring that may lock is no use to an RT thread");

 public:
  static constexpr std::size_t kCapacity = Capacity;

  SpscRing() noexcept = default;
  SpscRing(const SpscRing&) = delete;
  SpscRing& operator=(const SpscRing&) = delete;
  ~SpscRing() = default;

  //! Producer only. False (and nothing stored) when the ring is full.
  bool try_push(const T& item) noexcept {
    const std::size_t head = head_.load(std::memory_order_relaxed);  // only we write head
    if (head - tail_cache_ == Capacity) {
      // The cached tail is stale at worst (too small): refresh before giving up.
      tail_cache_ = tail_.load(std::memory_order_acquire);
      if (head - tail_cache_ == Capacity) return false;
    }
    slots_[head & kMask] = item;
    // Release: the slot's contents are visible before the consumer sees the new head.
    head_.store(head + 1, std::memory_order_release);
    return true;
  }

  //! Consumer only. False when the ring is empty.
  bool try_pop(T& out) noexcept {
    const std::size_t tail = tail_.load(std::memory_order_relaxed);  // only we write tail
    if (tail == head_cache_) {
      head_cache_ = head_.load(std::memory_order_acquire);
      if (tail == head_cache_) return false;
    }
    out = slots_[tail & kMask];
    // Release: the slot is read before the producer may overwrite it.
    tail_.store(tail + 1, std::memory_order_release);
    return true;
  }

  //! Records waiting; exact when neither side is running, a snapshot otherwise.
  std::size_t size_approx() const noexcept {
    const std::size_t tail = tail_.load(std::memory_order_acquire);
    const std::size_t head = head_.load(std::memory_order_acquire);
    return head - tail;
  }

 private:
  static constexpr std::size_t kMask = Capacity - 1;
  // Counters run freely (wrapping at 2^64 is centuries away at any rate) and
  // live on their own cache lines with the side that writes them, so the two
  // threads do not bounce one line between their cores on every record.
  alignas(64) std::atomic<std::size_t> head_{0};
  std::size_t tail_cache_ = 0;  //!< producer's last view of tail_
  alignas(64) std::atomic<std::size_t> tail_{0};
  std::size_t head_cache_ = 0;  //!< consumer's last view of head_
  alignas(64) std::array<T, Capacity> slots_{};
};

}  // namespace cms::core
