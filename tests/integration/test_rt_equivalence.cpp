// cms-ik run's loop against the offline simulator: with no plant delay the same
// trajectory (compared from the two log files), and with the paper's 0.04 s delay
// every constraint still holds at the drive (SimDrive refuses nothing).
#include "test_rt_harness.hpp"

#include "rt/log_drain.hpp"
#include "run_log.hpp"
#include "simulate.hpp"

#include "log_table.hpp"
#include "temp_dir.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <string>

using namespace cms;
using app::CycleRecord;

namespace {

constexpr std::int64_t kComputeNs = 150'000;

struct Sec5Logs {
  test::LogTable rt;
  test::LogTable sim;
  app::LoopOutcome out;
  std::uint64_t n = 0;  //!< cycles that follow the reference (the rest is the final stop)
};

//! paper-sec5 for its 20 s, once through the RT loop (FakeClock, delay 0) and
//! once through simulate(), both written by the real log writers.
const Sec5Logs& sec5_logs() {
  static const Sec5Logs logs = [] {
    test::TempDir dir("rt-eq");
    const app::Scenario* sc = app::find_scenario("paper-sec5");
    const core::ControllerConfig cfg = core::paper_default();
    Sec5Logs L;
    L.n = app::cycle_count(sc->default_duration_s, cfg.ik.Ts_s);

    test::RigSetup s;
    s.run_cycles = L.n;
    s.compute_ns = [](std::size_t) { return kComputeNs; };
    test::Rig rig(s);
    std::vector<CycleRecord> recs;
    L.out = rig.run(recs);
    app::RunLogWriter rt_log;
    REQUIRE(rt_log.open(dir.file("rt.csv"), app::rt_log_columns()));
    app::LogDrain drain(cfg.robot, cfg.ik.Ts_s, recs.size(), &rt_log);
    for (const CycleRecord& r : recs) drain.consume(r);
    REQUIRE(rt_log.close());

    app::SimulationSetup setup;
    setup.cfg = cfg;
    const app::ScenarioReference ref(*sc, core::task_value(cfg.robot, sc->start_q()));
    setup.reference = &ref;
    setup.q_start_rad = sc->start_q();
    setup.duration_s = sc->default_duration_s;
    app::RunLogWriter sim_log;
    REQUIRE(sim_log.open(dir.file("sim.csv")));
    app::simulate(setup, &sim_log);
    REQUIRE(sim_log.close());

    L.rt = test::LogTable::parse(test::read_file(dir.file("rt.csv")));
    L.sim = test::LogTable::parse(test::read_file(dir.file("sim.csv")));
    return L;
  }();
  return logs;
}

std::string joint_col(const char* prefix, int j, const char* suffix) {
  return std::string(prefix) + std::to_string(j) + suffix;
}

}  // namespace

TEST_CASE("delay 0: the RT loop reproduces cms-ik simulate over paper-sec5 (max |dq| <= 1e-9 rad)") {
  const Sec5Logs& L = sec5_logs();
  REQUIRE(L.sim.rows() == L.n);
  REQUIRE(L.rt.rows() >= L.n);
  CHECK(L.out.counters.overruns == 0);
  double max_dq = 0.0;
  double max_du = 0.0;
  std::size_t differing_cells = 0;
  for (std::size_t k = 0; k < L.n; ++k) {
    CHECK(L.rt.col("t_s")[k] == L.sim.col("t_s")[k]);
    for (int j = 1; j <= core::kJoints; ++j) {
      max_dq = std::fmax(max_dq, std::fabs(L.rt.col(joint_col("q", j, "_rad"))[k] - L.sim.col(joint_col("q", j, "_rad"))[k]));
      max_du = std::fmax(max_du,
                         std::fabs(L.rt.col(joint_col("u", j, "_rad_s"))[k] - L.sim.col(joint_col("u", j, "_rad_s"))[k]));
    }
    // Every column the simulator writes, cell by cell.
    for (const std::string& c : L.sim.names()) differing_cells += L.rt.col(c)[k] != L.sim.col(c)[k] ? 1U : 0U;
  }
  MESSAGE("max |dq| = " << max_dq << " rad, max |du| = " << max_du << " rad/s over " << L.n
                        << " cycles; cells differing: " << differing_cells);
  CHECK(max_dq <= 1e-9);
  CHECK(max_dq == 0.0);          // bit-identical, in fact: the same doubles in the same order
  CHECK(differing_cells == 0U);
  // With no delay the measurement is the previous target.
  for (std::size_t k = 1; k < L.n; ++k) {
    for (int j = 1; j <= core::kJoints; ++j) {
      CHECK(L.rt.col(joint_col("q", j, "_rad"))[k] == L.rt.col(joint_col("target", j, "_rad"))[k - 1]);
    }
  }
}

TEST_CASE("delay 0: the run then stops at rest, inside the limits") {
  const Sec5Logs& L = sec5_logs();
  CHECK(L.out.reason == app::ExitReason::Completed);
  CHECK(L.out.stopped_at_rest);
  const std::size_t last = L.rt.rows() - 1;
  CHECK(L.rt.col("stop_phase")[last] == 1.0);  // the IK's own stop settled
  CHECK_FALSE(L.out.braked);
  for (int j = 1; j <= core::kJoints; ++j) {
    CHECK(std::fabs(L.rt.col(joint_col("u", j, "_rad_s"))[last]) < app::LoopSettings{}.stop_speed_rad_s);
  }
}

TEST_CASE("the paper's plant delay: paper-sec5 keeps every constraint at the drive, zero protection faults") {
  const core::ControllerConfig cfg = core::paper_default();
  const core::RobotModel& m = cfg.robot;
  const app::Scenario* sc = app::find_scenario("paper-sec5");
  test::RigSetup s;
  s.delay_s = app::SimDriveSettings{}.delay_s;  // the paper's plant delay
  s.run_cycles = app::cycle_count(sc->default_duration_s, cfg.ik.Ts_s);
  s.compute_ns = [](std::size_t) { return kComputeNs; };
  test::Rig rig(s);
  std::vector<CycleRecord> recs;
  const app::LoopOutcome out = rig.run(recs);

  CHECK(out.reason == app::ExitReason::Completed);
  CHECK(out.stopped_at_rest);
  MESSAGE("final stop: " << out.counters.stop_cycles << " cycles, " << out.counters.brake_cycles
                         << " of them joint brake");
  CHECK(out.drive_stats.protection_faults == 0);
  CHECK(out.drive_stats.errors == 0);
  CHECK(out.fault.code == hal::DriveFault::None);
  CHECK(out.drive_stats.writes == recs.size());

  // Exactly what the drive was sent: targets in range, steps within Ts*qd_max,
  // and the first difference of the steps within Ts^2*qdd_max.
  const double Ts = cfg.ik.Ts_s;
  double q2_max_target = -1e9;
  double q2_max_meas = -1e9;
  std::size_t bad_pos = 0;
  std::size_t bad_step = 0;
  std::size_t bad_acc = 0;
  core::Vec6 prev_target = rig.q_start;
  core::Vec6 prev_step = core::Vec6::Zero();
  for (const CycleRecord& r : recs) {
    const core::Vec6& t = r.ctl.target_rad;
    const core::Vec6 step = t - prev_target;
    for (int i = 0; i < core::kJoints; ++i) {
      bad_pos += (t(i) < m.q_min_rad(i) - 1e-12 || t(i) > m.q_max_rad(i) + 1e-12) ? 1U : 0U;
      bad_step += std::fabs(step(i)) > Ts * m.qd_max_rad_s(i) * (1 + 1e-12) ? 1U : 0U;
      bad_acc += std::fabs(step(i) - prev_step(i)) > Ts * Ts * m.qdd_max_rad_s2(i) * (1 + 1e-9) ? 1U : 0U;
    }
    q2_max_target = std::fmax(q2_max_target, t(1));
    q2_max_meas = std::fmax(q2_max_meas, r.q_meas_rad(1));
    prev_target = t;
    prev_step = step;
  }
  CHECK(bad_pos == 0);
  CHECK(bad_step == 0);
  CHECK(bad_acc == 0);
  // Joint 2 runs into its upper limit (-42 deg in the model) in this experiment.
  MESSAGE("joint 2: max target " << core::rad2deg(q2_max_target) << " deg, max measured "
                                 << core::rad2deg(q2_max_meas) << " deg, limit " << core::rad2deg(m.q_max_rad(1)));
  CHECK(q2_max_target <= m.q_max_rad(1) + 1e-12);
  CHECK(q2_max_meas <= m.q_max_rad(1) + 1e-12);
  CHECK(q2_max_target > m.q_max_rad(1) - core::deg2rad(1.0));  // it did get there

  // The summary's own constraint check, on the same records.
  app::LogDrain drain(m, Ts, recs.size(), nullptr);
  for (const CycleRecord& r : recs) drain.consume(r);
  const app::RunFigures f = drain.figures();
  CHECK(f.violations.position == 0);
  CHECK(f.violations.velocity == 0);
  CHECK(f.violations.acceleration == 0);
}
