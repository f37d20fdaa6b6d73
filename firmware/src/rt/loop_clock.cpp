// PosixClock: CLOCK_MONOTONIC (never stepped by NTP or the operator) and
// TIMER_ABSTIME sleeps, retried on EINTR so SIGTERM cannot shorten a period.
#include "rt/loop_clock.hpp"

#include <cerrno>
#include <ctime>

namespace cms::app {
namespace {

constexpr std::int64_t kNsPerS = 1'000'000'000;

}  // namespace

std::int64_t PosixClock::now_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * kNsPerS + ts.tv_nsec;
}

void PosixClock::sleep_until_ns(std::int64_t t_ns) noexcept {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(t_ns / kNsPerS);
  ts.tv_nsec = static_cast<long>(t_ns % kNsPerS);
  // clock_nanosleep returns the error instead of setting errno.
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

}  // namespace cms::app
