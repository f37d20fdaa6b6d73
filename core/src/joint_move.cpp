// The double-S profile in closed form (its three cases) and its synchronisation over six joints.
#include "cms/core/joint_move.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace cms::core {

DoubleS double_s(double h, double v_max, double a_max, double j_max) noexcept {
  DoubleS p;
  p.h = h;
  p.j = j_max;
  if (!(h > 0.0)) return p;
  // Can the speed limit be reached? The ramp to v_max takes Ta; a_max is reached on the way
  // only when v_max j_max >= a_max^2 (else the acceleration is a triangle of peak sqrt(v j)).
  if (v_max * j_max >= a_max * a_max) {
    p.Tj = a_max / j_max;
    p.Ta = p.Tj + v_max / a_max;
  } else {
    p.Tj = std::sqrt(v_max / j_max);
    p.Ta = 2.0 * p.Tj;
  }
  p.Tv = h / v_max - p.Ta;
  if (p.Tv < 0.0) {
    // v_max is not reached: the two ramps meet. With a_max reached (h >= 2 a^3 / j^2),
    // h = a (Ta - Tj) Ta; else a triangular acceleration, h = 2 j Tj^3.
    p.Tv = 0.0;
    if (h >= 2.0 * a_max * a_max * a_max / (j_max * j_max)) {
      p.Tj = a_max / j_max;
      p.Ta = 0.5 * (p.Tj + std::sqrt(p.Tj * p.Tj + 4.0 * h / a_max));
    } else {
      p.Tj = std::cbrt(h / (2.0 * j_max));
      p.Ta = 2.0 * p.Tj;
    }
  }
  p.a_peak = j_max * p.Tj;
  p.v_peak = p.a_peak * (p.Ta - p.Tj);
  return p;
}

double DoubleS::position(double t) const noexcept {
  const double T = duration();
  if (!(h > 0.0) || t <= 0.0) return 0.0;
  if (t >= T) return h;
  // Point symmetry s(T - t) = h - s(t): the second half mirrors the first.
  if (t > 0.5 * T) return h - position(T - t);
  const double s_Ta = 0.5 * v_peak * Ta;  // the acceleration phase is symmetric about Ta/2
  if (t >= Ta) return s_Ta + v_peak * (t - Ta);
  if (t <= Tj) return j * t * t * t / 6.0;
  if (t <= Ta - Tj) {
    const double d = t - Tj;
    return j * Tj * Tj * Tj / 6.0 + 0.5 * j * Tj * Tj * d + 0.5 * a_peak * d * d;
  }
  const double r = Ta - t;
  return s_Ta - v_peak * r + j * r * r * r / 6.0;
}

Vec6 JointMove::at(double t) const noexcept {
  if (t >= duration()) return to;  // exactly the goal, not from + D * 1 in rounding
  return from + (to - from) * sigma.position(t);
}

JointMove plan_joint_move(const RobotModel& m, const Vec6& from, const Vec6& to, double speed,
                          const Vec6& jerk_max) noexcept {
  JointMove mv;
  mv.from = from;
  mv.to = to;
  constexpr double kInf = std::numeric_limits<double>::infinity();
  double V = kInf;
  double A = kInf;
  double J = kInf;
  for (int i = 0; i < kJoints; ++i) {
    const double d = std::fabs(to(i) - from(i));
    if (!(d > 0.0)) continue;
    V = std::min(V, speed * m.qd_max_rad_s(i) / d);
    A = std::min(A, speed * m.qdd_max_rad_s2(i) / d);
    J = std::min(J, jerk_max(i) / d);
  }
  if (V < kInf) mv.sigma = double_s(1.0, V, A, J);
  return mv;
}

}  // namespace cms::core
