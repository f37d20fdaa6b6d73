// CLOCK_MONOTONIC behind MonoClock.
#include "cms/hal/can/mono_clock.hpp"

#include <ctime>

namespace cms::hal {

std::int64_t SteadyMonoClock::now_ns() const noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  // int64 arithmetic: tv_sec is a 32-bit long on armhf.
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + static_cast<std::int64_t>(ts.tv_nsec);
}

}  // namespace cms::hal
