// Time-synchronised, jerk-limited joint-space point-to-point moves (start, park poses):
// every joint on one straight line in joint space, one double-S profile, rest to rest.
#pragma once

#include "cms/core/robot_model.hpp"

namespace cms::core {

//! The 1-D rest-to-rest double-S (7-segment, jerk-limited) profile of minimum time for a
//! distance h >= 0 under speed, acceleration and jerk bounds (Biagiotti & Melchiorri,
//! "Trajectory Planning for Automatic Machines and Robots", Sec. 3.4, v0 = v1 = 0): jerk
//! +-j over Tj, constant acceleration up to Ta, cruise Tv, and the mirror image.
struct DoubleS {
  double h = 0.0;     //!< distance
  double j = 0.0;     //!< jerk of the ramps
  double Tj = 0.0;    //!< length of one jerk ramp
  double Ta = 0.0;    //!< acceleration phase (= deceleration phase)
  double Tv = 0.0;    //!< constant-speed phase
  double v_peak = 0.0;
  double a_peak = 0.0;

  double duration() const noexcept { return 2.0 * Ta + Tv; }
  //! Position at t (clamped to [0, duration]): 0 at the start, h at the end.
  double position(double t) const noexcept;
};

//! The minimum-time profile for h under (v_max, a_max, j_max), all > 0.
DoubleS double_s(double h, double v_max, double a_max, double j_max) noexcept;

//! A move from q_from to q_to: q(t) = q_from + (q_to - q_from) sigma(t), sigma the double-S of
//! unit distance whose bounds are the tightest any joint allows: V = min F qd_max_i / |D_i|,
//! A = min F qdd_max_i / |D_i|, J = min jerk_max_i / |D_i| over the joints that move. In
//! that family (every joint on the straight line, starting and ending together at rest, within
//! F qd_max, F qdd_max and jerk_max) its duration is the minimum.
struct JointMove {
  Vec6 from = Vec6::Zero();
  Vec6 to = Vec6::Zero();
  DoubleS sigma;  //!< unit distance; duration 0 when nothing moves

  double duration() const noexcept { return sigma.duration(); }
  //! The joint positions at time t since the start (from before 0, to after the end).
  Vec6 at(double t) const noexcept;
};

//! speed in (0, 1] scales qd_max and qdd_max; jerk_max per joint, > 0.
JointMove plan_joint_move(const RobotModel& m, const Vec6& from, const Vec6& to, double speed,
                          const Vec6& jerk_max) noexcept;

}  // namespace cms::core
