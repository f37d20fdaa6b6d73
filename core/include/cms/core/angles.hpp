// Angle helpers: wrapping of differences into (-pi, pi].
// Used for the alpha and Euler-angle components of the task error.
#pragma once

#include <cmath>

namespace cms::core {

//! Wrap an angle to (-pi, pi]. Finite input only (callers validate first).
inline double wrap_angle(double a) noexcept {
  constexpr double kTwoPi = 6.283185307179586476925;
  double w = std::remainder(a, kTwoPi);  // in [-pi, pi]
  if (w <= -3.14159265358979323846) w += kTwoPi;
  return w;
}

}  // namespace cms::core
