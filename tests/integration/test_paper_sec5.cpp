// The paper's Section V experiment, run through cms_app for 20 s and checked
// from the log file it writes, row by row, against robot-model.md's acceptance table.
#include "scenarios.hpp"
#include "simulate.hpp"
#include "simulate_command.hpp"

#include "log_table.hpp"
#include "temp_dir.hpp"

#include "cms/core/angles.hpp"
#include "cms/core/kinematics.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

using namespace cms;
using core::deg2rad;
using core::rad2deg;

namespace {

// The acceptance table of docs/robot-model.md (windows, not model numbers).
constexpr double kRdotNominal_m_s = 0.25;
constexpr double kRdotTol_m_s = 0.005;
constexpr double kRdotWindowFrom_s = 1.0;
constexpr double kRdotWindowTo_s = 2.2;
constexpr double kSigmaS0Min = 0.14;
constexpr double kSigmaS0Max = 0.16;
constexpr double kT1Threshold_m_s = 0.245;
constexpr double kT1Min_s = 2.2;
constexpr double kT1Max_s = 2.8;
constexpr double kLockMin_s = 3.0;
constexpr double kLockMax_s = 3.6;
constexpr double kAtRestBy_s = 3.7;
// "At rest" for joint 2: |u2| below this from then on. The table gives no
// number; 0.5 deg/s is far below anything the run commands while moving.
constexpr double kAtRest_deg_s = 0.5;
constexpr double kPrimaryErrorMax_deg = 0.5;
constexpr double kSigmaPMin = 1.0;
constexpr double kStoppedFrom_s = 15.0;
constexpr double kStopped_deg_s = 1.0;

//! 1e-12 relative to the bound, at least 1e-12 absolute: rounding only.
double tol(double bound) { return 1e-12 * std::max(std::fabs(bound), 1.0); }

struct Sec5Run {
  test::LogTable log;
  app::RunSummary summary;
};

//! One 20 s run shared by the test cases (it is deterministic).
const Sec5Run& sec5_run() {
  static const Sec5Run run = [] {
    test::TempDir dir("sec5");
    app::SimulateOptions o;
    o.scenario = "paper-sec5";
    o.log_file = dir.file("sec5-log.csv");
    o.summary_file = dir.file("sec5-summary.json");
    const app::CommandResult r = app::run_simulate_command(o);
    REQUIRE_MESSAGE(r.exit_code == app::kExitOk, r.error);
    REQUIRE(r.summary.has_value());
    return Sec5Run{test::LogTable::parse(test::read_file(o.log_file)), *r.summary};
  }();
  return run;
}

std::string jcol(const char* prefix, int joint, const char* suffix) {
  return std::string(prefix) + std::to_string(joint) + suffix;
}

}  // namespace

TEST_CASE("the scenario is the Section V trajectory: r(q0) + t * 0.25 m/s along R") {
  const core::ControllerConfig cfg = core::paper_default();
  const app::Scenario* s = app::find_scenario("paper-sec5");
  REQUIRE(s != nullptr);
  CHECK(s->default_duration_s == 20.0);
  const core::Vec6 q0 = s->start_q();
  CHECK(q0 == core::paper_q0());
  const core::Vec6 r0 = core::task_value(cfg.robot, q0);
  for (double t : {0.0, 1.0, 7.5}) {
    const app::RefSample ref = s->generate(r0, t);
    core::Vec6 expect = r0;
    expect(0) += kRdotNominal_m_s * t;
    CHECK((ref.r_d - expect).cwiseAbs().maxCoeff() < 1e-12);
    CHECK(ref.rd_dot(0) == kRdotNominal_m_s);
    CHECK(ref.rd_dot.tail<5>().isZero());
  }
}

TEST_CASE("the log starts with exactly the columns of log-format.md") {
  const std::vector<std::string> contract = {
      "t_s",          "q1_rad",     "q2_rad",      "q3_rad",       "q4_rad",     "q5_rad",   "q6_rad",
      "u1_rad_s",     "u2_rad_s",   "u3_rad_s",    "u4_rad_s",     "u5_rad_s",   "u6_rad_s", "rd_R_m",
      "rd_alpha_rad", "rd_z_m",     "rd_roll_rad", "rd_pitch_rad", "rd_yaw_rad", "r_R_m",    "r_alpha_rad",
      "r_z_m",        "r_roll_rad", "r_pitch_rad", "r_yaw_rad",    "sigma_P",    "sigma_S",  "sigma_T",
      "scale",        "scale_case", "locked_mask", "status"};
  const std::vector<std::string>& names = sec5_run().log.names();
  REQUIRE(names.size() >= contract.size());
  CHECK(std::vector<std::string>(names.begin(), names.begin() + static_cast<std::ptrdiff_t>(contract.size())) ==
        contract);
}

TEST_CASE("Section V acceptance table, from the log") {
  const core::ControllerConfig cfg = core::paper_default();
  const core::RobotModel& m = cfg.robot;
  const double Ts = cfg.ik.Ts_s;
  const test::LogTable& log = sec5_run().log;
  const std::vector<double>& t = log.col("t_s");
  const std::size_t n = log.rows();
  REQUIRE(n == app::cycle_count(20.0, Ts));
  for (std::size_t k = 0; k < n; ++k) REQUIRE(t[k] == static_cast<double>(k) * Ts);

  const std::vector<double>& R = log.col("r_R_m");
  const std::vector<double>& z = log.col("r_z_m");
  auto rdot = [&](std::size_t k) { return (R[k + 1] - R[k]) / Ts; };
  auto zdot = [&](std::size_t k) { return (z[k + 1] - z[k]) / Ts; };

  SUBCASE("R-dot = 0.25 m/s +- 0.005 on [1.0, 2.2] s") {
    double worst = 0.0;
    for (std::size_t k = 0; k + 1 < n; ++k) {
      if (t[k] < kRdotWindowFrom_s || t[k] > kRdotWindowTo_s) continue;
      worst = std::max(worst, std::fabs(rdot(k) - kRdotNominal_m_s));
    }
    MESSAGE("max |R-dot - 0.25| on [1.0, 2.2] s: " << worst << " m/s");
    CHECK(worst <= kRdotTol_m_s);
  }

  SUBCASE("sigma_S(0) in [0.14, 0.16]") {
    const double s0 = log.col("sigma_S")[0];
    MESSAGE("sigma_S(0) = " << s0);
    CHECK(s0 >= kSigmaS0Min);
    CHECK(s0 <= kSigmaS0Max);
  }

  SUBCASE("T1: R-dot first below 0.245 in [2.2, 2.8] s, with z decreasing") {
    // After the start-up acceleration phase, which the window above shows is over by 1 s.
    std::size_t k1 = n;
    for (std::size_t k = 0; k + 1 < n; ++k) {
      if (t[k] >= kRdotWindowFrom_s && rdot(k) < kT1Threshold_m_s) {
        k1 = k;
        break;
      }
    }
    REQUIRE(k1 < n);
    MESSAGE("T1 = " << t[k1] << " s (R-dot " << rdot(k1) << " m/s, z-dot " << zdot(k1) << " m/s)");
    CHECK(t[k1] >= kT1Min_s);
    CHECK(t[k1] <= kT1Max_s);
    CHECK(zdot(k1) < 0.0);
  }

  SUBCASE("T2: joint 2 locks in [3.0, 3.6] s, is at rest by 3.7 s, never passes q_max(2)") {
    const std::vector<double>& mask = log.col("locked_mask");
    const std::vector<double>& u2 = log.col("u2_rad_s");
    const std::vector<double>& q2 = log.col("q2_rad");
    std::size_t onset = n;
    for (std::size_t k = 0; k < n; ++k) {
      if ((static_cast<unsigned>(mask[k]) & 2U) != 0U) {
        onset = k;
        break;
      }
    }
    REQUIRE(onset < n);
    // At rest: the first row from which |u2| stays below the threshold to the end.
    std::size_t rest = n;
    while (rest > 0 && std::fabs(u2[rest - 1]) < deg2rad(kAtRest_deg_s)) --rest;
    REQUIRE(rest < n);
    const double q2_max_seen = *std::max_element(q2.begin(), q2.end());
    MESSAGE("joint 2 lock onset " << t[onset] << " s; at rest (|u2| < " << kAtRest_deg_s << " deg/s) from " << t[rest]
                                  << " s; max q2 - q_max(2) = " << (q2_max_seen - m.q_max_rad(1)) << " rad");
    CHECK(t[onset] >= kLockMin_s);
    CHECK(t[onset] <= kLockMax_s);
    CHECK(t[rest] <= kAtRestBy_s);
    CHECK(q2_max_seen <= m.q_max_rad(1) + tol(m.q_max_rad(1)));
    // The summary agrees with the log, and joint 2 stays locked to the end.
    const auto& events = sec5_run().summary.figures.lock_events;
    const auto j2 = std::find_if(events.begin(), events.end(), [](const app::LockEvent& e) { return e.joint == 2; });
    REQUIRE(j2 != events.end());
    CHECK(j2->onset_s == t[onset]);
    CHECK_FALSE(j2->release_s.has_value());
  }

  SUBCASE("primary task kept: |roll|, |pitch| error < 0.5 deg, sigma_P > 1, every row") {
    double worst = 0.0;
    double min_sp = 1e300;
    for (std::size_t k = 0; k < n; ++k) {
      for (const char* a : {"roll_rad", "pitch_rad"}) {
        const double e = core::wrap_angle(log.col(std::string("rd_") + a)[k] - log.col(std::string("r_") + a)[k]);
        worst = std::max(worst, std::fabs(e));
      }
      min_sp = std::min(min_sp, log.col("sigma_P")[k]);
    }
    MESSAGE("max primary error " << rad2deg(worst) << " deg; min sigma_P " << min_sp);
    CHECK(rad2deg(worst) < kPrimaryErrorMax_deg);
    CHECK(min_sp > kSigmaPMin);
    CHECK(sec5_run().summary.figures.max_primary_error_rad == doctest::Approx(worst).epsilon(1e-12));
  }

  SUBCASE("the cabin stops: every |u_i| < 1 deg/s for t >= 15 s") {
    double worst = 0.0;
    for (std::size_t k = 0; k < n; ++k) {
      if (t[k] < kStoppedFrom_s) continue;
      for (int j = 1; j <= core::kJoints; ++j) worst = std::max(worst, std::fabs(log.col(jcol("u", j, "_rad_s"))[k]));
    }
    MESSAGE("max |u_i| for t >= 15 s: " << rad2deg(worst) << " deg/s");
    CHECK(rad2deg(worst) < kStopped_deg_s);
  }

  SUBCASE("constraints (4) every cycle, from the logged commands") {
    int bad_q = 0;
    int bad_v = 0;
    int bad_a = 0;
    for (int j = 1; j <= core::kJoints; ++j) {
      const int i = j - 1;
      const std::vector<double>& q = log.col(jcol("q", j, "_rad"));
      const std::vector<double>& u = log.col(jcol("u", j, "_rad_s"));
      const double lo = m.q_min_rad(i);
      const double hi = m.q_max_rad(i);
      const double vmax = m.qd_max_rad_s(i);
      const double dmax = Ts * m.qdd_max_rad_s2(i);
      for (std::size_t k = 0; k < n; ++k) {
        // The pose the command leads to is the next row's q (or, after the last row, q + Ts u).
        const double q_next = k + 1 < n ? q[k + 1] : q[k] + Ts * u[k];
        const double u_prev = k > 0 ? u[k - 1] : 0.0;
        bad_q += (q[k] < lo - tol(lo) || q[k] > hi + tol(hi) || q_next < lo - tol(lo) || q_next > hi + tol(hi));
        bad_v += std::fabs(u[k]) > vmax + tol(vmax);
        bad_a += std::fabs(u[k] - u_prev) > dmax + tol(dmax);
      }
    }
    CHECK(bad_q == 0);
    CHECK(bad_v == 0);
    CHECK(bad_a == 0);
    const app::ConstraintViolations& v = sec5_run().summary.figures.violations;
    CHECK(v.position == 0);
    CHECK(v.velocity == 0);
    CHECK(v.acceleration == 0);
  }
}
