// The real-time loop (RtLoop on the fake clock, SimDrive) at the robot's 0.04 s delay with
// the configured predictor, as `cms-ik run --drive sim` runs it, and the following-error stop.
#include "simulate.hpp"
#include "test_rt_harness.hpp"

#include "cms/core/angles.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <vector>

using namespace cms;
using app::CycleRecord;
using app::LoopPhase;
using core::rad2deg;

namespace {

//! What the arm did: SimDrive's measurement is the executed position (no quantisation).
struct Motion {
  double max_speed_following_from15 = 0.0;  //!< rad/s, finite differences of q_meas
  double max_primary_err = 0.0;             //!< |roll|, |pitch| of r(q_meas) (the reference's are 0)
  int violations = 0;                       //!< (4) on q_meas and on the targets
};

//! `faulty`: joints whose executed speed and acceleration belong to an injected fault (a drive
//! that sticks stops at once), not to the commands; their positions are still checked.
Motion motion(const std::vector<CycleRecord>& recs, const core::ControllerConfig& cfg, core::JointMask faulty = 0) {
  const core::RobotModel& m = cfg.robot;
  const double Ts = cfg.ik.Ts_s;
  Motion r;
  for (std::size_t k = 0; k < recs.size(); ++k) {
    const core::Vec6& q = recs[k].q_meas_rad;
    const core::Vec6& t = recs[k].ctl.target_rad;
    for (int j = 0; j < core::kJoints; ++j) {
      for (const double x : {q(j), t(j)}) r.violations += (x < m.q_min_rad(j) - 1e-12 || x > m.q_max_rad(j) + 1e-12);
      if (k >= 1) {
        // The commands: target steps within Ts qd_max, their differences within Ts^2 qdd_max.
        const double step = t(j) - recs[k - 1].ctl.target_rad(j);
        r.violations += std::fabs(step) > Ts * m.qd_max_rad_s(j) * (1 + 1e-12);
        r.violations += std::fabs(recs[k].ctl.u_rad_s(j) - recs[k].ctl.u_prev_rad_s(j)) >
                        Ts * m.qdd_max_rad_s2(j) * (1 + 1e-12);
      }
      if (core::has_joint(faulty, j)) continue;
      if (k >= 1) {
        const double v = (q(j) - recs[k - 1].q_meas_rad(j)) / Ts;
        r.violations += std::fabs(v) > m.qd_max_rad_s(j) * (1 + 1e-12);
        if (recs[k].t_s >= 15.0 && recs[k].ctl.phase == LoopPhase::Running) {
          r.max_speed_following_from15 = std::max(r.max_speed_following_from15, std::fabs(v));
        }
      }
      if (k >= 2) {
        const double a = (q(j) - 2 * recs[k - 1].q_meas_rad(j) + recs[k - 2].q_meas_rad(j)) / (Ts * Ts);
        r.violations += std::fabs(a) > m.qdd_max_rad_s2(j) * (1 + 1e-9);
      }
    }
    const core::Vec6 pose = core::task_value(m, q);
    r.max_primary_err = std::max({r.max_primary_err, std::fabs(pose(3)), std::fabs(pose(4))});
  }
  return r;
}

}  // namespace

TEST_CASE("cms-ik run --drive sim defaults: 0.04 s plant, predictor on, quiet from 15 s, the IK's stop settles") {
  test::RigSetup s;
  s.delay_s = app::SimDriveSettings{}.delay_s;
  s.predictor_delay_s = core::paper_default().ik.predictor_delay_s;  // what run takes from the configuration
  REQUIRE(s.delay_s == 0.04);
  REQUIRE(*s.predictor_delay_s == 0.04);
  s.run_cycles = app::cycle_count(20.0, core::paper_default().ik.Ts_s);
  test::Rig rig(s);
  std::vector<CycleRecord> recs;
  const app::LoopOutcome out = rig.run(recs);
  const Motion mo = motion(recs, rig.cfg);
  MESSAGE("max executed speed from 15 s " << rad2deg(mo.max_speed_following_from15) << " deg/s, executed primary error "
                                          << rad2deg(mo.max_primary_err) << " deg, stop " << out.counters.stop_cycles
                                          << " cycles");
  CHECK(out.reason == app::ExitReason::Completed);
  CHECK(out.stopped_at_rest);
  CHECK_FALSE(out.braked);
  CHECK(out.counters.brake_cycles == 0);
  CHECK(rad2deg(mo.max_speed_following_from15) < 1.0);
  CHECK(rad2deg(mo.max_primary_err) < 0.5);
  CHECK(mo.violations == 0);
  CHECK(out.drive_stats.protection_faults == 0);
  CHECK(out.max_following_error_rad == 0.0);  // model = plant: c is exactly 0
}

TEST_CASE("following error: a drive that sticks or lags on A3 stops the run safely, naming the joint") {
  const core::ControllerConfig cfg = core::paper_default();
  const double Ts = cfg.ik.Ts_s;
  for (const double tau : {0.0, 0.5}) {
    CAPTURE(tau);
    hal::SimDriveConfig faults;
    faults.lag_joint = 3;
    faults.lag_from_cycle = 150;  // 1.8 s into paper-sec5: A3 moving at ~20 deg/s
    faults.lag_time_constant_s = tau;
    test::RigSetup s;
    s.delay_s = 0.04;
    s.run_cycles = app::cycle_count(20.0, Ts);
    s.drive_overrides = &faults;
    test::Rig rig(s);
    std::vector<CycleRecord> recs;
    const app::LoopOutcome out = rig.run(recs);
    CHECK(out.reason == app::ExitReason::FollowingError);
    CHECK(out.following_error_joint == 3);
    CHECK(out.stopped_at_rest);
    CHECK(out.drive_disabled);
    // Detected once the error has been beyond the window for the configured time.
    const auto fault = std::find_if(recs.begin(), recs.end(), [](const CycleRecord& r) { return r.ctl.following_fault; });
    REQUIRE(fault != recs.end());
    const auto beyond = std::find_if(recs.begin(), recs.end(), [&](const CycleRecord& r) {
      return std::fabs(r.ctl.correction_rad(2)) > cfg.ik.following_error_rad;
    });
    REQUIRE(beyond != recs.end());
    const auto cycles_beyond = static_cast<double>(fault->cycle - beyond->cycle + 1);
    MESSAGE("A3 beyond the window from t = " << beyond->t_s << " s, fault at " << fault->t_s << " s");
    CHECK(cycles_beyond == std::ceil(cfg.ik.following_error_time_s / Ts - 1e-9));
    // From the fault on: the joint brake, every command within the limits, to rest.
    for (auto r = fault; r != recs.end(); ++r) CHECK(r->ctl.phase == LoopPhase::Braking);
    CHECK(motion(recs, rig.cfg, 0x04).violations == 0);
    CHECK(out.drive_stats.protection_faults == 0);
  }
}
