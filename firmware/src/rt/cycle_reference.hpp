// The reference as the real-time loop sees it: one non-blocking, allocation-free
// call per cycle; built-in scenarios, CSV files and the UDP stream all fit behind it.
#pragma once

#include "reference_source.hpp"

#include <array>
#include <cstddef>
#include <cstdint>

namespace cms::app {

//! A source's own fault and drop counters for the run summary (the UDP stream's
//! drops per reason, ...): a fixed table of static names, so filling it costs nothing.
struct ReferenceCounters {
  static constexpr std::size_t kMax = 24;
  std::array<const char*, kMax> names{};  //!< static strings, JSON-safe keys
  std::array<std::uint64_t, kMax> values{};
  std::size_t count = 0;
  //! Appends one counter; beyond kMax it is dropped (a source has only a few).
  void add(const char* name, std::uint64_t value) noexcept {
    if (count == kMax) return;
    names[count] = name;
    values[count] = value;
    ++count;
  }
};

enum class StreamState : std::uint8_t {
  Waiting = 0,       //!< no sample accepted yet (robot held at rest)
  Streaming = 1,     //!< fresh samples
  Holding = 2,       //!< no valid sample for >= hold_after_missed_cycles: r_d held, rd_dot = 0
  TimedOut = 3,      //!< no valid sample for stream_timeout_s: the run must come to rest and exit
  StartTimedOut = 4, //!< never received a first sample within start_timeout_s
};

class CycleReference {
 public:
  virtual ~CycleReference() = default;
  //! The reference for cycle k at nominal time t_k = k Ts. Never blocks, never allocates.
  virtual RefSample next(std::uint64_t cycle, double t_s) noexcept = 0;
  //! State after the last next() call; file and scenario sources are always Streaming.
  virtual StreamState state() const noexcept { return StreamState::Streaming; }
  //! Adds this source's counters to `out` (for the summary, read after the loop).
  //! Deterministic sources have none.
  virtual void counters(ReferenceCounters& out) const noexcept { (void)out; }
};

//! Adapter for the deterministic sources (scenarios, CSV files).
class SampledReference final : public CycleReference {
 public:
  explicit SampledReference(const ReferenceSource& src) noexcept : src_(src) {}
  RefSample next(std::uint64_t /*cycle*/, double t_s) noexcept override { return src_.sample(t_s); }

 private:
  const ReferenceSource& src_;
};

}  // namespace cms::app
