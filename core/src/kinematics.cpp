// Forward kinematics, task value and analytic Jacobians of the serial chain.
// Conventions: docs/robot-model.md (joint offsets, local axes, RPY).
#include "cms/core/kinematics.hpp"

#include "cms/core/angles.hpp"

#include <Eigen/Geometry>

#include <cmath>

namespace cms::core {
namespace {

struct Chain {
  std::array<Vec3, kJoints> origin;  // world position of each joint
  std::array<Vec3, kJoints> axis;    // world direction of each joint axis
  Pose head;
  Pose flange;
};

Chain walk_chain(const RobotModel& m, const Vec6& q) noexcept {
  Chain c;
  Vec3 o = Vec3::Zero();
  Mat3 R = Mat3::Identity();
  for (int i = 0; i < kJoints; ++i) {
    const auto iu = static_cast<std::size_t>(i);
    o += R * m.joint_origin_m[iu];
    c.origin[iu] = o;
    c.axis[iu] = R * m.joint_axis[iu];
    R = R * Eigen::AngleAxisd(q(i), m.joint_axis[iu]).toRotationMatrix();
  }
  c.flange.p_m = o + R * m.flange_offset_m;
  c.flange.R = R;
  c.head.p_m = c.flange.p_m + R * m.head_offset_m;
  c.head.R = R;
  return c;
}

Vec6 task_from_pose(const Pose& head) noexcept {
  Vec6 r;
  const Vec3& p = head.p_m;
  r(0) = std::hypot(p.x(), p.y());
  r(1) = std::atan2(p.y(), p.x());
  r(2) = p.z();
  r.tail<3>() = rpy_from_matrix(head.R);
  return r;
}

}  // namespace

Vec3 rpy_from_matrix(const Mat3& R) noexcept {
  Vec3 e;
  e(0) = std::atan2(R(2, 1), R(2, 2));
  e(1) = std::atan2(-R(2, 0), std::hypot(R(2, 1), R(2, 2)));
  e(2) = std::atan2(R(1, 0), R(0, 0));
  return e;
}

Mat3 matrix_from_rpy(const Vec3& rpy) noexcept {
  return (Eigen::AngleAxisd(rpy(2), Vec3::UnitZ()) * Eigen::AngleAxisd(rpy(1), Vec3::UnitY()) *
          Eigen::AngleAxisd(rpy(0), Vec3::UnitX()))
      .toRotationMatrix();
}

Pose forward_flange(const RobotModel& m, const Vec6& q) noexcept { return walk_chain(m, q).flange; }

Pose forward_head(const RobotModel& m, const Vec6& q) noexcept { return walk_chain(m, q).head; }

Vec6 task_value(const RobotModel& m, const Vec6& q) noexcept { return task_from_pose(walk_chain(m, q).head); }

TaskKinematics task_kinematics(const RobotModel& m, const IkParams& par, const Vec6& q) noexcept {
  const Chain c = walk_chain(m, q);
  TaskKinematics out;
  out.flags = kStatusOk;
  out.r = task_from_pose(c.head);

  // Geometric Jacobian of the head point: J_p,i = w_i x (p - o_i), J_w,i = w_i.
  Eigen::Matrix<double, 3, kJoints> Jp;
  Eigen::Matrix<double, 3, kJoints> Jw;
  for (int i = 0; i < kJoints; ++i) {
    const auto iu = static_cast<std::size_t>(i);
    Jp.col(i) = c.axis[iu].cross(c.head.p_m - c.origin[iu]);
    Jw.col(i) = c.axis[iu];
  }

  // E(eta)^-1 maps world angular velocity to RPY rates; it has 1/cos(pitch).
  const double pitch = out.r(4);
  const double yaw = out.r(5);
  double cp = std::cos(pitch);
  if (std::fabs(cp) < par.cos_pitch_min) {
    cp = std::copysign(par.cos_pitch_min, cp);
    out.flags |= kPitchSingular;
  }
  const double sp = std::sin(pitch);
  const double cy = std::cos(yaw);
  const double sy = std::sin(yaw);
  Mat3 Einv;
  Einv << cy / cp, sy / cp, 0.0,  //
      -sy, cy, 0.0,               //
      sp * cy / cp, sp * sy / cp, 1.0;

  out.J_ce.topRows<3>() = Jp;
  out.J_ce.bottomRows<3>() = Einv * Jw;

  // eq. (3): T(xi) maps [x_dot, y_dot] to [R_dot, alpha_dot]; it has 1/R.
  double R = out.r(0);
  if (R < par.R_min_m) {
    R = par.R_min_m;
    out.flags |= kRadialSingular;
  }
  const double ca = std::cos(out.r(1));
  const double sa = std::sin(out.r(1));
  out.J = out.J_ce;
  out.J.row(0) = ca * out.J_ce.row(0) + sa * out.J_ce.row(1);
  out.J.row(1) = (-sa * out.J_ce.row(0) + ca * out.J_ce.row(1)) / R;
  return out;
}

}  // namespace cms::core
