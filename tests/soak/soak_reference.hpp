// Seeded random cabin trajectories for the soak: segments of a few seconds (holds, steps, ramps, sines
// on a drifting centre) toward targets inside, near and far beyond the workspace, with jumps and dropouts.
#pragma once

#include "rt/cycle_reference.hpp"

#include "cms/core/kinematics.hpp"
#include "cms/core/robot_model.hpp"
#include "splitmix64.hpp"

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

namespace cms::test {

class SoakReference final : public app::CycleReference {
 public:
  struct Stats {
    std::uint64_t segments = 0;
    std::uint64_t easy_segments = 0;        //!< small slow moves about the last feasible target
    std::uint64_t feasible_segments = 0;    //!< target = r(q), q within 30 % of the range about the neutral pose
    std::uint64_t infeasible_segments = 0;  //!< target pushed far beyond the workspace
    std::uint64_t jumps = 0;                //!< discontinuities (steps, jumps at a segment start)
    std::uint64_t holds = 0;
    std::uint64_t invalid_cycles = 0;       //!< samples with valid = false
    std::uint64_t nan_samples = 0;          //!< samples with a NaN coordinate (the IK must reject them)

    Stats& operator+=(const Stats& o) noexcept {
      segments += o.segments;
      easy_segments += o.easy_segments;
      feasible_segments += o.feasible_segments;
      infeasible_segments += o.infeasible_segments;
      jumps += o.jumps;
      holds += o.holds;
      invalid_cycles += o.invalid_cycles;
      nan_samples += o.nan_samples;
      return *this;
    }
  };

  //! q_neutral: the start pose, on the IK branch the run stays on (CLIK follows continuously).
  SoakReference(const core::ControllerConfig& cfg, const core::Vec6& q_neutral, std::uint64_t seed) noexcept
      : m_(cfg.robot),
        Ts_(cfg.ik.Ts_s),
        q0_(q_neutral),
        rng_(seed ^ 0x50a4'50a4'50a4'50a4ULL),
        cur_(core::task_value(cfg.robot, q_neutral)),
        home_(cur_) {}

  app::RefSample next(std::uint64_t cycle, double t_s) noexcept override {
    if (t_s >= t_end_) new_segment(t_s);
    app::RefSample out;
    const double tau = t_s - t0_;
    for (int i = 0; i < core::kJoints; ++i) {
      const Axis& a = axis_[static_cast<std::size_t>(i)];
      // Centre: from the segment's start value to its target, linearly over ramp_s, then held.
      const double f = ramp_s_ > 0.0 ? std::fmin(tau / ramp_s_, 1.0) : 1.0;
      const double centre = a.start + f * (a.target - a.start);
      const double centre_dot = tau < ramp_s_ ? (a.target - a.start) / ramp_s_ : 0.0;
      // Sine about it, starting at zero offset so the segment is continuous unless it jumped.
      const double ph = a.omega * tau + a.phase;
      out.r_d(i) = centre + a.amp * (std::sin(ph) - std::sin(a.phase));
      out.rd_dot(i) = centre_dot + a.amp * a.omega * std::cos(ph);
    }
    cur_ = out.r_d;
    out.valid = !(t_s >= invalid_from_ && t_s < invalid_to_);
    if (!out.valid) ++stats_.invalid_cycles;
    if (cycle == nan_cycle_) {
      out.r_d(static_cast<int>(cycle % core::kJoints)) = std::numeric_limits<double>::quiet_NaN();
      ++stats_.nan_samples;
    }
    return out;
  }

  const Stats& stats() const noexcept { return stats_; }

 private:
  struct Axis {
    double start = 0.0;
    double target = 0.0;
    double amp = 0.0;
    double omega = 0.0;
    double phase = 0.0;
  };


  //! r(q) of a q drawn about the neutral pose, `spread` of each half-range either side, clamped to the
  //! limits: a pose the robot can reach. Spread 1 reaches other IK branches (elbow, wrist flipped),
  //! which continuous CLIK from this branch cannot reach within the limits: infeasible in practice.
  core::Vec6 reachable_pose(double spread) noexcept {
    core::Vec6 q;
    for (int i = 0; i < core::kJoints; ++i) {
      const double half = 0.5 * (m_.q_max_rad(i) - m_.q_min_rad(i));
      q(i) = std::fmin(std::fmax(q0_(i) + spread * rng_.sym(half), m_.q_min_rad(i)), m_.q_max_rad(i));
    }
    return core::task_value(m_, q);
  }

  void new_segment(double t_s) noexcept {
    ++stats_.segments;
    t0_ = t_s;
    core::Vec6 start = cur_;
    if (!std::isfinite(start.sum())) start = home_;
    core::Vec6 target = home_;
    bool gentle = false;
    const double kind = rng_.u01();
    // The robot is slow next to a stream (joint 4 brakes from full speed for 2.3 s): easy segments last
    // long enough for the arm to arrive and follow; hard ones are short, so it is always catching up.
    if (kind < 0.5) {
      // Easy: a slow move about the last target drawn near the neutral pose.
      for (int i = 0; i < core::kJoints; ++i) target(i) = home_(i) + rng_.sym(i == 0 || i == 2 ? 0.1 : 0.05);
      gentle = true;
      t_end_ = t_s + rng_.uniform(4.0, 12.0);
      ++stats_.easy_segments;
    } else if (kind < 0.75) {
      target = reachable_pose(0.3);  // a cueing-sized excursion
      home_ = target;
      t_end_ = t_s + rng_.uniform(2.0, 8.0);
      ++stats_.feasible_segments;
    } else if (kind < 0.9) {
      // Far across the workspace (past what one branch of continuous CLIK reaches inside the limits), and
      // near its edge either side.
      target = reachable_pose(0.7);
      for (int i = 0; i < core::kJoints; ++i) target(i) += rng_.sym(i == 0 || i == 2 ? 0.3 : 0.2);
      t_end_ = t_s + rng_.uniform(1.0, 6.0);
    } else {
      // Far out: metres beyond the reach, and tilted well past what the cabin can take. Angle offsets
      // stay within ~70 deg: larger ones wind the wrist (joints 4 and 6) onto its +-180 deg limits, from
      // where the IK, which only ever moves locally, can reach no neutral pose again (checked: the rest
      // of such a run is spent with both locked), so the soak would see one pose for hours.
      target = reachable_pose(0.3);
      target(0) += rng_.uniform(-1.5, 4.0);
      target(1) += rng_.sym(1.5);
      target(2) += rng_.sym(4.0);
      for (int i = 3; i < core::kJoints; ++i) target(i) += rng_.sym(1.2);
      t_end_ = t_s + rng_.uniform(1.0, 4.0);
      ++stats_.infeasible_segments;
    }
    if (!gentle && rng_.chance(0.15)) {
      // A jump: the stream moves the cabin up to 1 m / 0.5 rad in one sample.
      for (int i = 0; i < core::kJoints; ++i) start(i) += rng_.sym(i == 0 || i == 2 ? 1.0 : 0.5);
      ++stats_.jumps;
    }
    const double shape = rng_.u01();
    ramp_s_ = 0.0;
    for (Axis& a : axis_) a = Axis{};
    if (gentle) {
      // A ramp over most of the segment, and now and then a small slow sway on top.
      ramp_s_ = rng_.uniform(0.5, 1.0) * (t_end_ - t0_);
      if (shape < 0.5) {
        for (int i = 0; i < core::kJoints; ++i) {
          Axis& a = axis_[static_cast<std::size_t>(i)];
          a.amp = rng_.u01() * 0.03;
          a.omega = 2.0 * core::kPi * rng_.uniform(0.05, 0.3);
          a.phase = rng_.uniform(0.0, 2.0 * core::kPi);
        }
      }
    } else if (shape < 0.1) {
      target = start;  // hold where it is
      ++stats_.holds;
    } else if (shape < 0.25) {
      start = target;  // a step to the target
      ++stats_.jumps;
    } else {
      // A ramp (aggressive: from 0.2 s), and on most segments a sine on top (up to 1.5 Hz).
      ramp_s_ = rng_.uniform(0.2, t_end_ - t0_);
      if (shape >= 0.5) {
        for (int i = 0; i < core::kJoints; ++i) {
          Axis& a = axis_[static_cast<std::size_t>(i)];
          a.amp = rng_.u01() * (i == 0 || i == 2 ? 0.5 : 0.4);
          a.omega = 2.0 * core::kPi * rng_.uniform(0.05, 1.5);
          a.phase = rng_.uniform(0.0, 2.0 * core::kPi);
        }
      }
    }
    for (int i = 0; i < core::kJoints; ++i) {
      axis_[static_cast<std::size_t>(i)].start = start(i);
      axis_[static_cast<std::size_t>(i)].target = target(i);
    }
    // Dropouts: a stretch without valid samples, or one NaN sample.
    invalid_from_ = invalid_to_ = -1.0;
    if (rng_.chance(0.05)) {
      invalid_from_ = rng_.uniform(t0_, t_end_);
      invalid_to_ = invalid_from_ + rng_.uniform(0.05, 1.0);
    }
    nan_cycle_ = std::numeric_limits<std::uint64_t>::max();
    // Cycle k runs at k Ts (the fake clock never overruns), so this cycle lies inside the segment.
    if (rng_.chance(0.02)) nan_cycle_ = static_cast<std::uint64_t>(std::llround(rng_.uniform(t0_, t_end_) / Ts_));
  }

  const core::RobotModel& m_;
  double Ts_;
  core::Vec6 q0_;
  SplitMix64 rng_;
  core::Vec6 cur_;
  core::Vec6 home_;  //!< the last target drawn inside the workspace
  std::array<Axis, core::kJoints> axis_{};
  double t0_ = 0.0;
  double t_end_ = -1.0;
  double ramp_s_ = 0.0;
  double invalid_from_ = -1.0;
  double invalid_to_ = -1.0;
  std::uint64_t nan_cycle_ = std::numeric_limits<std::uint64_t>::max();
  Stats stats_{};
};

}  // namespace cms::test
