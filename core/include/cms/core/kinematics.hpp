// Forward kinematics to the pilot head, the task r = [R, alpha, z, roll, pitch, yaw],
// the analytic Cartesian/Euler Jacobian J_CE (eq. 2) and the task Jacobian J = T J_CE (eq. 3).
#pragma once

#include "cms/core/robot_model.hpp"
#include "cms/core/status.hpp"

namespace cms::core {

struct Pose {
  Vec3 p_m;
  Mat3 R;
};

//! Roll-pitch-yaw of R = Rz(yaw) Ry(pitch) Rx(roll): [roll, pitch, yaw].
Vec3 rpy_from_matrix(const Mat3& R) noexcept;
//! R = Rz(yaw) Ry(pitch) Rx(roll).
Mat3 matrix_from_rpy(const Vec3& rpy) noexcept;

//! Flange frame at q (orientation = F0 at q = 0).
Pose forward_flange(const RobotModel& m, const Vec6& q) noexcept;
//! Pilot head frame F_P at q.
Pose forward_head(const RobotModel& m, const Vec6& q) noexcept;
//! Task value r(q); alpha and the angles in (-pi, pi].
Vec6 task_value(const RobotModel& m, const Vec6& q) noexcept;

struct TaskKinematics {
  Vec6 r;          //!< task value r(q)
  Mat6 J_ce;       //!< eq. (2): [p_dot; eta_dot] = J_CE q_dot
  Mat6 J;          //!< eq. (3): r_dot = T(xi) J_CE q_dot
  Status flags = 0;  //!< kRadialSingular / kPitchSingular when a parametrisation bound was used
};

//! Everything the cycle needs from the geometry, in one pass over the chain.
//! Near R = 0 the 1/R of T uses R_min; near pitch = +-90 deg the 1/cos of
//! E^-1 uses cos_pitch_min (with the sign of cos): J stays finite and bounded,
//! and the flags say so.
TaskKinematics task_kinematics(const RobotModel& m, const IkParams& p, const Vec6& q) noexcept;

}  // namespace cms::core
