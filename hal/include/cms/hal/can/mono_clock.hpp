// Monotonic time for the CAN master and the drives' simulator: real (CLOCK_MONOTONIC)
// in the executables, a fake one that a loopback bus advances in unit tests.
#pragma once

#include <cstdint>

namespace cms::hal {

class MonoClock {
 public:
  MonoClock() = default;
  MonoClock(const MonoClock&) = delete;
  MonoClock& operator=(const MonoClock&) = delete;
  virtual ~MonoClock() = default;
  virtual std::int64_t now_ns() const noexcept = 0;
};

//! CLOCK_MONOTONIC.
class SteadyMonoClock final : public MonoClock {
 public:
  std::int64_t now_ns() const noexcept override;
};

//! Time that moves only when told (tests; LoopbackBus advances it while waiting).
class ManualMonoClock final : public MonoClock {
 public:
  std::int64_t now_ns() const noexcept override { return now_ns_; }
  void set(std::int64_t t_ns) noexcept { now_ns_ = t_ns; }
  void advance(std::int64_t dt_ns) noexcept { now_ns_ += dt_ns; }

 private:
  std::int64_t now_ns_ = 0;
};

}  // namespace cms::hal
