// pi, and the wrapping of angle differences into (-pi, pi]: for the alpha and Euler-angle
// components of the task error.
#pragma once

#include <cmath>

namespace cms::core {

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kTwoPi = 2.0 * kPi;  // the double nearest 2 pi: doubling is exact

//! Wrap an angle to (-pi, pi]. Finite input only (callers validate first).
inline double wrap_angle(double a) noexcept {
  double w = std::remainder(a, kTwoPi);  // in [-pi, pi]
  if (w <= -kPi) w += kTwoPi;
  return w;
}

}  // namespace cms::core
