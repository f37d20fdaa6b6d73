// The time base of the real-time loop, injectable: PosixClock in the program,
// FakeClock (fake_clock.hpp) in tests, so deadline logic is checked by counts.
#pragma once

#include <cstdint>

namespace cms::app {

class LoopClock {
 public:
  virtual ~LoopClock() = default;
  //! Monotonic time in ns (arbitrary origin).
  virtual std::int64_t now_ns() noexcept = 0;
  //! Returns at or after the absolute time t (same origin as now_ns()).
  virtual void sleep_until_ns(std::int64_t t_ns) noexcept = 0;
};

//! CLOCK_MONOTONIC with absolute clock_nanosleep: deadlines do not drift with
//! the time spent computing, and a signal that interrupts the sleep just resumes it.
class PosixClock final : public LoopClock {
 public:
  std::int64_t now_ns() noexcept override;
  void sleep_until_ns(std::int64_t t_ns) noexcept override;
};

}  // namespace cms::app
