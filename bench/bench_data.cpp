// Seeded configuration and cycle-input sets of the benchmarks (see bench_data.hpp).
// Every set is a pure function of (n, seed): the SVD, IK-cycle and KDL benchmarks share them.
#include "bench_data.hpp"

#include "cms/core/kinematics.hpp"

#include <algorithm>
#include <array>
#include <cmath>

namespace cms::bench {
namespace {

using core::deg2rad;
using core::kJoints;

constexpr double kMargin = deg2rad(10.0);

bool far_from_singular(const core::ControllerConfig& cfg, const Vec6& q) {
  const core::RobotModel& m = cfg.robot;
  if (std::fabs(q(4)) < kMargin) return false;                          // wrist straight
  if (std::fabs(q(2) - q3_stretched(m)) < kMargin) return false;        // elbow stretched
  const Vec6 r = core::task_value(m, q);
  return r(0) > 0.3 && std::fabs(std::cos(r(4))) > std::sin(kMargin);  // R -> 0, pitch -> 90 deg
}

Vec6 random_inside(const core::RobotModel& m, Rng& rng, double margin) {
  Vec6 q;
  for (int i = 0; i < kJoints; ++i) q(i) = rng.uniform(m.q_min_rad(i) + margin, m.q_max_rad(i) - margin);
  return q;
}

// A reference close to where the robot is, moving: what a motion-cueing stream looks like.
void fill_reference(const core::ControllerConfig& cfg, const Vec6& q, Rng& rng, IkCase& c) {
  const core::RobotModel& m = cfg.robot;
  const Vec6 r = core::task_value(m, q);
  constexpr std::array<double, 6> kOffset = {0.02, 0.01, 0.02, 0.01, 0.01, 0.01};
  constexpr std::array<double, 6> kRate = {0.1, 0.05, 0.1, 0.1, 0.1, 0.1};
  for (int i = 0; i < kJoints; ++i) {
    const auto iu = static_cast<std::size_t>(i);
    c.in.r_d(i) = r(i) + rng.uniform(-kOffset[iu], kOffset[iu]);
    c.in.rd_dot(i) = rng.uniform(-kRate[iu], kRate[iu]);
    c.in.u_prev_rad_s(i) = rng.uniform(-0.5, 0.5) * m.qd_max_rad_s(i);
  }
  c.in.q_meas_rad = q;
  c.in.has_reference = true;
  c.state.r_d_held = c.in.r_d;
  c.state.have_reference = true;
  c.state.q_est_rad = q;
  c.state.have_q = true;
}

}  // namespace

const char* set_name(Set s) noexcept {
  switch (s) {
    case Set::Nominal:
      return "nominal";
    case Set::NearSingular:
      return "near_singular";
    case Set::Locked:
      return "locked";
  }
  return "?";
}

double q3_stretched(const core::RobotModel& m) noexcept {
  return std::atan2(m.joint_origin_m[3].z(), m.joint_origin_m[4].x());
}

std::vector<Vec6> configurations(const core::ControllerConfig& cfg, Set set, int n, std::uint64_t seed) {
  const core::RobotModel& m = cfg.robot;
  Rng rng(seed);
  std::vector<Vec6> out;
  out.reserve(static_cast<std::size_t>(n));
  static constexpr std::array<double, 5> kDelta = {0.0, 1e-9, 1e-6, 1e-4, 1e-2};
  while (static_cast<int>(out.size()) < n) {
    Vec6 q = random_inside(m, rng, kMargin);
    switch (set) {
      case Set::Nominal:
        if (!far_from_singular(cfg, q)) continue;
        break;
      case Set::NearSingular: {
        const int k = static_cast<int>(out.size());
        const double d = kDelta[static_cast<std::size_t>(k % 5)] * ((k / 5) % 2 == 0 ? 1.0 : -1.0);
        const int which = (k / 10) % 3;  // elbow, wrist, both
        if (which != 1) q(2) = q3_stretched(m) + d;
        if (which != 0) q(4) = d;
        break;
      }
      case Set::Locked: {
        // A random non-empty subset of joints within 1e-4 .. 0.05 rad of one of its limits.
        const int subset = rng.integer(1, 63);
        for (int i = 0; i < kJoints; ++i) {
          if (((subset >> i) & 1) == 0) continue;
          const double e = std::pow(10.0, rng.uniform(-4.0, std::log10(0.05)));
          q(i) = rng.integer(0, 1) == 0 ? m.q_max_rad(i) - e : m.q_min_rad(i) + e;
        }
        break;
      }
    }
    out.push_back(q);
  }
  return out;
}

std::vector<IkCase> ik_cases(const core::ControllerConfig& cfg, Set set, int n, std::uint64_t seed) {
  const core::RobotModel& m = cfg.robot;
  const std::vector<Vec6> qs = configurations(cfg, set, set == Set::Locked ? 4 * n : n, seed);
  Rng rng(seed ^ 0x5eedULL);
  std::vector<IkCase> out;
  out.reserve(static_cast<std::size_t>(n));
  for (const Vec6& q : qs) {
    if (static_cast<int>(out.size()) == n) break;
    IkCase c;
    fill_reference(cfg, q, rng, c);
    if (set == Set::Locked) {
      // Drive every joint that sits next to a limit into it, at speed: the reference is r at a
      // configuration 0.3 rad beyond the limit, the previous command heads there at up to qd_max.
      Vec6 beyond = q;
      for (int i = 0; i < kJoints; ++i) {
        const double up = m.q_max_rad(i) - q(i);
        const double down = q(i) - m.q_min_rad(i);
        if (std::min(up, down) > 0.06) continue;
        const double dir = up < down ? 1.0 : -1.0;
        beyond(i) += dir * 0.3;
        c.in.u_prev_rad_s(i) = dir * rng.uniform(0.2, 1.0) * m.qd_max_rad_s(i);
      }
      c.in.r_d = core::task_value(m, beyond);
      c.in.rd_dot.setZero();
      c.state.r_d_held = c.in.r_d;
      core::IkState st = c.state;
      if (core::ik_step(cfg, c.in, st).diag.locked == 0) continue;
    }
    out.push_back(c);
  }
  return out;
}

std::vector<IkCase> ik_cases_at(const core::ControllerConfig& cfg, const std::vector<Vec6>& qs, std::uint64_t seed) {
  Rng rng(seed ^ 0x5eedULL);
  std::vector<IkCase> out;
  out.reserve(qs.size());
  for (const Vec6& q : qs) {
    IkCase c;
    fill_reference(cfg, q, rng, c);
    out.push_back(c);
  }
  return out;
}

Mat6 geometric_jacobian(const core::ControllerConfig& cfg, const Vec6& q) {
  const core::TaskKinematics tk = core::task_kinematics(cfg.robot, cfg.ik, q);
  const double pitch = tk.r(4);
  const double yaw = tk.r(5);
  // E(eta): RPY rates -> world angular velocity, the inverse of the E^-1 of kinematics.cpp.
  core::Mat3 E;
  E << std::cos(yaw) * std::cos(pitch), -std::sin(yaw), 0.0,  //
      std::sin(yaw) * std::cos(pitch), std::cos(yaw), 0.0,    //
      -std::sin(pitch), 0.0, 1.0;
  Mat6 G;
  G.topRows<3>() = tk.J_ce.topRows<3>();
  G.bottomRows<3>() = E * tk.J_ce.bottomRows<3>();
  return G;
}

}  // namespace cms::bench
