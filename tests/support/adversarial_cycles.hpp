// Seeded adversarial single-cycle inputs of ik_step, shared by the timing test (bounded-work
// counts) and bench/wcet.cpp (worst-case compute time): header-only, depends on the core only.
#pragma once

#include "cms/core/ik_step.hpp"
#include "cms/core/kinematics.hpp"
#include "cms/core/robot_model.hpp"
#include "splitmix64.hpp"

#include <Eigen/LU>

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

namespace cms::test {

//! What makes a cycle hard, one family per kind.
enum class CycleKind : std::uint8_t {
  RandomFullRange,   //!< q uniform over the whole joint range, reference anywhere near
  ExactSingular,     //!< elbow stretched and/or wrist straight, exactly or within 1e-12 .. 1e-3 rad
  RadialSingular,    //!< head on the base axis (R -> 0) or close to it
  PitchSingular,     //!< head pitch at or near -90 deg (gimbal lock of the RPY angles)
  AllLocked,         //!< every joint next to a limit, driven into it at speed
  SomeLocked,        //!< a random subset next to its limits: locks spread over several passes
  NonFinite,         //!< NaN/Inf in the reference, its rate, the measurement or the previous command
  MaxScaling,        //!< reference far away or absurd (1e300): |w| at its bound, the box scales hard
  kCount
};

inline const char* cycle_kind_name(CycleKind k) noexcept {
  switch (k) {
    case CycleKind::RandomFullRange: return "random_full_range";
    case CycleKind::ExactSingular: return "exact_singular";
    case CycleKind::RadialSingular: return "radial_R_to_0";
    case CycleKind::PitchSingular: return "pitch_90";
    case CycleKind::AllLocked: return "all_locked";
    case CycleKind::SomeLocked: return "some_locked";
    case CycleKind::NonFinite: return "non_finite";
    case CycleKind::MaxScaling: return "max_scaling";
    case CycleKind::kCount: break;
  }
  return "?";
}

struct AdversarialCycle {
  core::IkInput in;
  core::IkState state;
  CycleKind kind = CycleKind::RandomFullRange;
  core::ScalingPolicy policy = core::ScalingPolicy::IncrementScaling;
  bool compensate = true;
};

//! Deterministic on every platform (SplitMix64, no <random> distributions): the same seed gives
//! the same cycles on x86-64, aarch64 and armhf.
class AdversarialGenerator {
 public:
  explicit AdversarialGenerator(std::uint64_t seed) noexcept : rng_(seed) {}

  AdversarialCycle next(const core::ControllerConfig& cfg) noexcept {
    const auto kind = static_cast<CycleKind>(below(static_cast<int>(CycleKind::kCount)));
    return make(cfg, kind);
  }

  AdversarialCycle make(const core::ControllerConfig& cfg, CycleKind kind) noexcept {
    const core::RobotModel& m = cfg.robot;
    AdversarialCycle c;
    c.kind = kind;
    c.policy = rng_.chance(0.25) ? core::ScalingPolicy::ClosestPoint : core::ScalingPolicy::IncrementScaling;
    c.compensate = !rng_.chance(0.1);
    core::Vec6 q = random_q(m);
    switch (kind) {
      case CycleKind::RandomFullRange:
        break;
      case CycleKind::ExactSingular: {
        const double d = small_delta();
        const int which = below(3);
        if (which != 1) q(2) = std::atan2(m.joint_origin_m[3].z(), m.joint_origin_m[4].x()) + d;
        if (which != 0) q(4) = d;
        break;
      }
      case CycleKind::RadialSingular:
        q(1) = rng_.uniform(core::deg2rad(-128.0), core::deg2rad(-95.0));
        head_over_base(cfg, q);
        for (int i = 0; i < core::kJoints; ++i) q(i) += small_delta();
        clamp_inside(m, q);
        break;
      case CycleKind::PitchSingular:
        // With A4 = 0 the head pitch is q2 + q3 + q5: pitch = -90 deg is a choice of q5.
        q(3) = 0.0;
        q(4) = -core::kPi / 2.0 - q(1) - q(2) + small_delta();
        clamp_inside(m, q);
        break;
      case CycleKind::AllLocked:
      case CycleKind::SomeLocked:
        break;
      case CycleKind::NonFinite:
      case CycleKind::MaxScaling:
      case CycleKind::kCount:
        break;
    }

    // Previous command: anywhere in B1, often on its border.
    for (int i = 0; i < core::kJoints; ++i) {
      const double lim = m.qd_max_rad_s(i);
      c.in.u_prev_rad_s(i) = rng_.chance(0.3) ? (rng_.chance(0.5) ? lim : -lim) : rng_.uniform(-lim, lim);
    }
    // Reference: near r(q), moving.
    const core::Vec6 r = core::task_value(m, q);
    for (int i = 0; i < core::kTask; ++i) {
      c.in.r_d(i) = r(i) + rng_.uniform(-0.2, 0.2);
      c.in.rd_dot(i) = rng_.uniform(-1.0, 1.0);
    }

    if (kind == CycleKind::AllLocked || kind == CycleKind::SomeLocked) {
      const int subset = kind == CycleKind::AllLocked ? 0x3F : 1 + below(62);
      core::Vec6 beyond = q;
      for (int i = 0; i < core::kJoints; ++i) {
        if (((subset >> i) & 1) == 0) continue;
        // Graded distances (1e-6 .. 0.1 rad) so that the joints reach their caps at different
        // passes of the lock loop; the command heads into the limit at up to qd_max.
        const double e = std::pow(10.0, rng_.uniform(-6.0, -1.0));
        const bool up = rng_.chance(0.5);
        q(i) = up ? m.q_max_rad(i) - e : m.q_min_rad(i) + e;
        beyond(i) = q(i) + (up ? 0.5 : -0.5);
        c.in.u_prev_rad_s(i) = (up ? 1.0 : -1.0) * rng_.uniform(0.0, 1.0) * m.qd_max_rad_s(i);
      }
      c.in.r_d = core::task_value(m, beyond);
      c.in.rd_dot.setZero();
    }
    if (kind == CycleKind::MaxScaling) {
      const double far = rng_.chance(0.5) ? 1e300 : 1e3;
      for (int i = 0; i < core::kTask; ++i) {
        c.in.r_d(i) = r(i) + (rng_.chance(0.5) ? far : -far);
        c.in.rd_dot(i) = rng_.chance(0.5) ? far : -far;
        // Previous command at full speed against the demanded direction: maximum increment.
        c.in.u_prev_rad_s(i) = (c.in.r_d(i) > r(i) ? -1.0 : 1.0) * m.qd_max_rad_s(i);
      }
    }
    c.in.q_meas_rad = q;
    c.in.has_reference = !rng_.chance(0.02);
    c.in.has_commanded = rng_.chance(0.3);
    c.in.q_cmd_rad = q + 0.01 * core::Vec6::Constant(rng_.uniform(-1.0, 1.0));

    if (kind == CycleKind::NonFinite) {
      constexpr std::array<double, 3> kBad = {std::numeric_limits<double>::quiet_NaN(),
                                              std::numeric_limits<double>::infinity(),
                                              -std::numeric_limits<double>::infinity()};
      const double bad = kBad[static_cast<std::size_t>(below(3))];
      const int where = below(4);
      const int i = below(core::kJoints);
      if (where == 0) c.in.r_d(i) = bad;
      if (where == 1) c.in.rd_dot(i) = bad;
      if (where == 2) c.in.q_meas_rad(i) = bad;
      if (where == 3) c.in.u_prev_rad_s(i) = bad;
    }

    // State: a previous valid reference and measurement, or none (the first cycle).
    c.state.have_reference = rng_.chance(0.9);
    c.state.r_d_held = r;
    c.state.have_q = rng_.chance(0.9);
    c.state.q_est_rad = q;
    return c;
  }

 private:
  int below(int n) noexcept { return static_cast<int>(rng_.next() % static_cast<std::uint64_t>(n)); }

  //! 0 exactly, or +-1e-12 .. 1e-3.
  double small_delta() noexcept {
    if (rng_.chance(0.3)) return 0.0;
    const double d = std::pow(10.0, rng_.uniform(-12.0, -3.0));
    return rng_.chance(0.5) ? d : -d;
  }

  core::Vec6 random_q(const core::RobotModel& m) noexcept {
    core::Vec6 q;
    for (int i = 0; i < core::kJoints; ++i) q(i) = rng_.uniform(m.q_min_rad(i), m.q_max_rad(i));
    return q;
  }

  static void clamp_inside(const core::RobotModel& m, core::Vec6& q) noexcept {
    q = q.cwiseMax(m.q_min_rad).cwiseMin(m.q_max_rad);
  }

  // Minimum-norm Newton steps on the head's (x, y) towards the base axis.
  static void head_over_base(const core::ControllerConfig& cfg, core::Vec6& q) noexcept {
    for (int it = 0; it < 40; ++it) {
      const core::Vec3 p = core::forward_head(cfg.robot, q).p_m;
      if (std::hypot(p.x(), p.y()) < 1e-13) break;
      const core::TaskKinematics tk = core::task_kinematics(cfg.robot, cfg.ik, q);
      const Eigen::Matrix<double, 2, core::kJoints> Jxy = tk.J_ce.topRows<2>();
      const Eigen::Matrix2d G = Jxy * Jxy.transpose();
      q -= Jxy.transpose() * G.inverse() * p.head<2>();
    }
    clamp_inside(cfg.robot, q);
  }

  SplitMix64 rng_;
};

}  // namespace cms::test
