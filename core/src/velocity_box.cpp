// Fig. 3 of the paper: the box B3 and the three ways a command is brought into it.
// Slab intersection of a line with a box; exact minimisation for the closest point.
#include "cms/core/velocity_box.hpp"

#include "cms/core/work_counters.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace cms::core {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

//! Interval of s with s*v inside the box on the masked joints (empty: lo > hi).
void line_box_interval(const Vec6& v, const JointBox& box, JointMask mask, double& s_lo, double& s_hi) noexcept {
  s_lo = -kInf;
  s_hi = kInf;
  for (int i = 0; i < kJoints; ++i) {
    if (!has_joint(mask, i)) continue;
    if (v(i) == 0.0) {
      if (box.lo(i) > 0.0 || box.hi(i) < 0.0) {
        s_lo = kInf;
        s_hi = -kInf;
      }
      continue;
    }
    double a = box.lo(i) / v(i);
    double b = box.hi(i) / v(i);
    if (a > b) std::swap(a, b);
    s_lo = std::max(s_lo, a);
    s_hi = std::min(s_hi, b);
  }
}

//! Squared distance from s*v to the box over the masked joints.
double dist_sq(double s, const Vec6& v, const JointBox& box, JointMask mask) noexcept {
  double d = 0.0;
  for (int i = 0; i < kJoints; ++i) {
    if (!has_joint(mask, i)) continue;
    const double x = s * v(i);
    const double e = x > box.hi(i) ? x - box.hi(i) : (x < box.lo(i) ? box.lo(i) - x : 0.0);
    d += e * e;
  }
  return d;
}

//! argmin over s >= 0 of dist(s v, box)^2: convex and piecewise quadratic in s,
//! with at most 12 breakpoints; on each piece the minimiser is explicit.
double closest_line_parameter(const Vec6& v, const JointBox& box, JointMask mask) noexcept {
  std::array<double, 2 * kJoints + 1> bp{};
  std::size_t n = 0;
  bp[n++] = 0.0;
  for (int i = 0; i < kJoints; ++i) {
    if (!has_joint(mask, i) || v(i) == 0.0) continue;
    for (double b : {box.lo(i) / v(i), box.hi(i) / v(i)}) {
      if (b > 0.0) bp[n++] = b;
    }
  }
  std::sort(bp.begin(), bp.begin() + static_cast<std::ptrdiff_t>(n));
  double best_s = 0.0;
  double best_d = dist_sq(0.0, v, box, mask);
  for (std::size_t k = 0; k < n; ++k) {
    CMS_WORK_COUNT(closest_pieces += 1);
    const double a = bp[k];
    // infinity() spelled out: clang-tidy 14 reports kInf in this conditional as a narrowing.
    const double b = (k + 1 < n) ? bp[k + 1] : std::numeric_limits<double>::infinity();
    // Active set on (a, b): evaluate at an interior point.
    const double mid = std::isinf(b) ? a + 1.0 : 0.5 * (a + b);
    double num = 0.0;
    double den = 0.0;
    for (int i = 0; i < kJoints; ++i) {
      if (!has_joint(mask, i)) continue;
      const double x = mid * v(i);
      if (x > box.hi(i)) {
        num += v(i) * box.hi(i);
        den += v(i) * v(i);
      } else if (x < box.lo(i)) {
        num += v(i) * box.lo(i);
        den += v(i) * v(i);
      }
    }
    double s = den > 0.0 ? num / den : a;
    s = std::clamp(s, a, std::isinf(b) ? std::max(a, s) : b);
    const double d = dist_sq(s, v, box, mask);
    if (d < best_d) {
      best_d = d;
      best_s = s;
    }
  }
  return best_s;
}

}  // namespace

bool JointBox::contains(const Vec6& u, JointMask mask) const noexcept {
  for (int i = 0; i < kJoints; ++i) {
    if (has_joint(mask, i) && (u(i) < lo(i) || u(i) > hi(i))) return false;
  }
  return true;
}

Vec6 JointBox::clamp(const Vec6& u) const noexcept { return u.cwiseMax(lo).cwiseMin(hi); }

JointBox velocity_box(const RobotModel& m, double Ts, const Vec6& u_prev) noexcept {
  const Vec6 du = Ts * m.qdd_max_rad_s2;
  JointBox b;
  b.lo = (-m.qd_max_rad_s).cwiseMax(u_prev - du);
  b.hi = m.qd_max_rad_s.cwiseMin(u_prev + du);
  return b;
}

ScaleResult scale_into_box(const Vec6& v, const Vec6& u_prev, const JointBox& box, JointMask mask,
                           ScalingPolicy policy) noexcept {
  CMS_WORK_COUNT(scale_calls += 1);
  ScaleResult r{v, 1.0, ScaleCase::Inside};
  if (box.contains(v, mask)) return r;

  auto masked_clamp = [&](const Vec6& x) {
    Vec6 out = v;
    for (int i = 0; i < kJoints; ++i) {
      if (has_joint(mask, i)) out(i) = std::clamp(x(i), box.lo(i), box.hi(i));  // rounding only
    }
    return out;
  };

  double s_lo = 0.0;
  double s_hi = 0.0;
  line_box_interval(v, box, mask, s_lo, s_hi);
  s_lo = std::max(s_lo, 0.0);
  if (s_lo <= s_hi && s_hi > 0.0) {
    // Fig. 3(a): the point of the segment nearest to v itself is at the border.
    const double s = std::clamp(1.0, s_lo, s_hi);
    r.u = masked_clamp(s * v);
    r.scale = s;
    r.kase = ScaleCase::Uniform;
    return r;
  }

  r.kase = ScaleCase::Increment;
  if (policy == ScalingPolicy::ClosestPoint) {
    const double s = closest_line_parameter(v, box, mask);
    r.u = masked_clamp(s * v);
    r.scale = s;
    return r;
  }

  // Fig. 3(b): largest s in [0, 1] with u_prev + s (v - u_prev) in the box.
  const Vec6 d = v - u_prev;
  double s = 1.0;
  for (int i = 0; i < kJoints; ++i) {
    if (!has_joint(mask, i)) continue;
    if (d(i) > 0.0) s = std::min(s, (box.hi(i) - u_prev(i)) / d(i));
    if (d(i) < 0.0) s = std::min(s, (box.lo(i) - u_prev(i)) / d(i));
  }
  s = std::max(s, 0.0);
  r.u = masked_clamp(u_prev + s * d);
  r.scale = s;
  return r;
}

}  // namespace cms::core
