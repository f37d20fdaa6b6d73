// Joint velocity/acceleration box B3 = B1 ∩ B2 and the scaling of Fig. 3.
// Everything is per-joint intervals; masked joints are left untouched.
#pragma once

#include "cms/core/robot_model.hpp"

namespace cms::core {

//! Per-joint interval [lo_i, hi_i] of admissible velocity commands.
struct JointBox {
  Vec6 lo;
  Vec6 hi;
  bool contains(const Vec6& u, JointMask mask = kAllJoints) const noexcept;
  Vec6 clamp(const Vec6& u) const noexcept;
};

//! B1 = {|u| <= qd_max}, B2 = {|u - u_prev| <= Ts qdd_max}, B3 = B1 ∩ B2.
//! Nonempty whenever |u_prev| <= qd_max (the caller guarantees it).
JointBox velocity_box(const RobotModel& m, double Ts, const Vec6& u_prev) noexcept;

enum class ScaleCase : std::uint8_t {
  Inside = 0,     //!< command already in B3
  Uniform = 1,    //!< Fig. 3(a): u = s v, same direction
  Increment = 2,  //!< Fig. 3(b): u = u_prev + s (v - u_prev), or the closest-point policy
};

struct ScaleResult {
  Vec6 u;        //!< scaled command (joints outside the mask: copied from v)
  double scale;  //!< s of Fig. 3 (1 when inside)
  ScaleCase kase;
};

//! Fig. 3 on the joints in `mask`: keep v if it lies in `box`; else scale it
//! uniformly along its supporting line (s > 0) when that line meets the box;
//! else apply `policy`. u_prev must lie in `box` (true for B3).
ScaleResult scale_into_box(const Vec6& v, const Vec6& u_prev, const JointBox& box, JointMask mask,
                           ScalingPolicy policy) noexcept;

}  // namespace cms::core
