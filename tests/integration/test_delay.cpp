// The IK on the robot's 0.04 s delay: `cms-ik simulate --delay` with the Smith predictor,
// checked from the log a user gets against the undelayed run, the executed motion, Section V.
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
#include <map>
#include <optional>
#include <string>
#include <vector>

using namespace cms;
using core::deg2rad;
using core::rad2deg;

namespace {

constexpr double kRobotDelay_s = 0.04;  // the plant of paper Sec. II (and of cms-host-sim)

std::string jcol(const char* prefix, int joint, const char* suffix) {
  return std::string(prefix) + std::to_string(joint) + suffix;
}

//! One `cms-ik simulate` run, its log read back from the file.
test::LogTable simulate(const std::string& scenario, double plant_delay, std::optional<double> model = std::nullopt,
                        app::RunSummary* summary = nullptr) {
  test::TempDir dir("delay");
  app::SimulateOptions o;
  o.scenario = scenario;
  o.delay_s = plant_delay;
  o.predictor_delay_s = model;
  o.log_file = dir.file("log.csv");
  o.summary_file = dir.file("summary.json");
  const app::CommandResult r = app::run_simulate_command(o);
  REQUIRE_MESSAGE(r.exit_code == app::kExitOk, r.error);
  if (summary != nullptr) *summary = *r.summary;
  return test::LogTable::parse(test::read_file(o.log_file));
}

//! Column `name` at time t (linear between rows, the first row before t = 0).
double at_time(const test::LogTable& log, const std::string& name, double t, double Ts) {
  const std::vector<double>& c = log.col(name);
  if (t <= 0.0) return c.front();
  const double x = t / Ts;
  const double j = std::floor(x + 1e-9);
  const auto i = std::min(static_cast<std::size_t>(j), c.size() - 1);
  const double w = x - j;
  if (w < 1e-9 || i + 1 >= c.size()) return c[i];
  return c[i] + w * (c[i + 1] - c[i]);
}

//! What the arm did, from the measured (= executed) joint positions of the log.
struct Executed {
  double max_speed_from15 = 0.0;   //!< max |dq/dt| by finite differences, t >= 15 s, rad/s
  double max_primary_err = 0.0;    //!< max |roll|, |pitch| of r(q_meas) against r_d(t - d), rad
  int violations = 0;              //!< (4) on q_meas: range, speed, acceleration
};

Executed executed(const test::LogTable& log, double plant_delay) {
  const core::ControllerConfig cfg = core::paper_default();
  const core::RobotModel& m = cfg.robot;
  const double Ts = cfg.ik.Ts_s;
  const std::size_t n = log.rows();
  Executed e;
  std::vector<core::Vec6> q(n);
  for (std::size_t k = 0; k < n; ++k) {
    for (int j = 0; j < core::kJoints; ++j) q[k](j) = log.col(jcol("q", j + 1, "_rad"))[k];
  }
  for (std::size_t k = 0; k < n; ++k) {
    const double t = log.col("t_s")[k];
    for (int j = 0; j < core::kJoints; ++j) {
      const double lo = m.q_min_rad(j);
      const double hi = m.q_max_rad(j);
      e.violations += (q[k](j) < lo - 1e-12 || q[k](j) > hi + 1e-12) ? 1 : 0;
      if (k >= 1) {
        const double v = (q[k](j) - q[k - 1](j)) / Ts;
        e.violations += std::fabs(v) > m.qd_max_rad_s(j) * (1 + 1e-12) ? 1 : 0;
        if (t >= 15.0) e.max_speed_from15 = std::max(e.max_speed_from15, std::fabs(v));
      }
      if (k >= 2) {
        const double a = (q[k](j) - 2 * q[k - 1](j) + q[k - 2](j)) / (Ts * Ts);
        e.violations += std::fabs(a) > m.qdd_max_rad_s2(j) * (1 + 1e-9) ? 1 : 0;
      }
    }
    const core::Vec6 r = core::task_value(m, q[k]);
    for (const int i : {3, 4}) {
      static const char* kRd[] = {"", "", "", "rd_roll_rad", "rd_pitch_rad"};
      const double rd = at_time(log, kRd[i], t - plant_delay, Ts);
      e.max_primary_err = std::max(e.max_primary_err, std::fabs(core::wrap_angle(rd - r(i))));
    }
  }
  return e;
}

double max_abs_u_from(const test::LogTable& log, double from_s) {
  double worst = 0.0;
  const std::vector<double>& t = log.col("t_s");
  for (int j = 1; j <= core::kJoints; ++j) {
    const std::vector<double>& u = log.col(jcol("u", j, "_rad_s"));
    for (std::size_t k = 0; k < u.size(); ++k) {
      if (t[k] >= from_s) worst = std::max(worst, std::fabs(u[k]));
    }
  }
  return worst;
}

}  // namespace

TEST_CASE("plant = model = 0.04 s: every scenario commands the undelayed trajectory, bit for bit") {
  const double Ts = core::paper_default().ik.Ts_s;
  for (const app::Scenario& sc : app::scenarios()) {
    const std::string name(sc.name);
    CAPTURE(name);
    const test::LogTable undelayed = simulate(name, 0.0);
    const test::LogTable delayed = simulate(name, kRobotDelay_s);
    REQUIRE(undelayed.rows() == delayed.rows());
    const std::size_t n = delayed.rows();
    std::size_t differing = 0;
    double shift_err = 0.0;
    for (int j = 1; j <= core::kJoints; ++j) {
      const std::vector<double>& q0 = undelayed.col(jcol("q", j, "_rad"));
      const std::vector<double>& target = delayed.col(jcol("target", j, "_rad"));
      const std::vector<double>& u0 = undelayed.col(jcol("u", j, "_rad_s"));
      const std::vector<double>& u = delayed.col(jcol("u", j, "_rad_s"));
      const std::vector<double>& q_meas = delayed.col(jcol("q", j, "_rad"));
      for (std::size_t k = 0; k < n; ++k) {
        // target_{k+1} of the delayed run is q_{k+1} of the undelayed one (its last row: q + Ts u).
        const double q_next = k + 1 < n ? q0[k + 1] : undelayed.col(jcol("target", j, "_rad"))[k];
        differing += (target[k] != q_next || u[k] != u0[k]) ? 1U : 0U;
        // The measurement is that trajectory d later: q0 read at t_k - d.
        const double shifted = at_time(undelayed, jcol("q", j, "_rad"), static_cast<double>(k) * Ts - kRobotDelay_s, Ts);
        shift_err = std::max(shift_err, std::fabs(q_meas[k] - shifted));
      }
    }
    CHECK(differing == 0);
    CHECK(shift_err < 1e-12);
    CHECK(delayed.col("ferr_max_rad") == std::vector<double>(n, 0.0));
  }
}

TEST_CASE("mismatch: plant 0.030 s and 0.052 s against the model's 0.04 s, on paper-sec5") {
  for (const auto& c : {std::pair{0.030, 0.5}, std::pair{0.052, 0.75}}) {
    const double plant = c.first;  // not a structured binding: doctest's CAPTURE takes it in a lambda
    const double primary_max_deg = c.second;
    CAPTURE(plant);
    app::RunSummary s;
    const test::LogTable log = simulate("paper-sec5", plant, kRobotDelay_s, &s);
    const Executed e = executed(log, plant);
    MESSAGE("plant " << plant << " s, model 0.04 s: executed primary error " << rad2deg(e.max_primary_err)
                     << " deg, max executed speed from 15 s " << rad2deg(e.max_speed_from15) << " deg/s, max |u| from 15 s "
                     << rad2deg(max_abs_u_from(log, 15.0)) << " deg/s, max |c| "
                     << rad2deg(s.figures.max_following_error_rad) << " deg");
    CHECK(rad2deg(e.max_speed_from15) < 1.0);
    CHECK(rad2deg(max_abs_u_from(log, 15.0)) < 1.0);
    CHECK(rad2deg(e.max_primary_err) < primary_max_deg);
    CHECK(e.violations == 0);
    const app::RunFigures& f = s.figures;
    CHECK(f.violations.position + f.violations.velocity + f.violations.acceleration == 0);
    CHECK(f.executed_violations.position + f.executed_violations.velocity + f.executed_violations.acceleration == 0);
    CHECK(f.exit_reason == "completed");  // the mismatch stays inside the following-error window

    // Section V's windows, shifted by the plant's delay (robot-model data in the test of paper-sec5).
    const core::RobotModel m = core::paper_default().robot;
    const double Ts = core::paper_default().ik.Ts_s;
    const std::vector<double>& t = log.col("t_s");
    std::vector<double> R(log.rows());
    std::vector<double> z(log.rows());
    for (std::size_t k = 0; k < log.rows(); ++k) {
      core::Vec6 q;
      for (int j = 0; j < core::kJoints; ++j) q(j) = log.col(jcol("q", j + 1, "_rad"))[k];
      const core::Vec6 r = core::task_value(m, q);
      R[k] = r(0);
      z[k] = r(2);
    }
    double rdot_err = 0.0;
    std::size_t t1 = log.rows();
    for (std::size_t k = 0; k + 1 < log.rows(); ++k) {
      const double rdot = (R[k + 1] - R[k]) / Ts;
      if (t[k] >= 1.0 + plant && t[k] <= 2.2 + plant) rdot_err = std::max(rdot_err, std::fabs(rdot - 0.25));
      if (t1 == log.rows() && t[k] >= 1.0 + plant && rdot < 0.245) {
        t1 = k;
        CHECK((z[k + 1] - z[k]) / Ts < 0.0);
      }
    }
    CHECK(rdot_err <= 0.005);
    REQUIRE(t1 < log.rows());
    CHECK(t[t1] >= 2.2 + plant);
    CHECK(t[t1] <= 2.8 + plant);
    const std::vector<double>& mask = log.col("locked_mask");
    const auto onset = static_cast<std::size_t>(
        std::find_if(mask.begin(), mask.end(), [](double v) { return (static_cast<unsigned>(v) & 2U) != 0U; }) -
        mask.begin());
    REQUIRE(onset < log.rows());
    CHECK(t[onset] >= 3.0);  // the lock acts on the commands; the arm follows d later
    CHECK(t[onset] <= 3.6);
    const std::vector<double>& q2 = log.col("q2_rad");
    CHECK(*std::max_element(q2.begin(), q2.end()) <= m.q_max_rad(1) + 1e-12);
    std::size_t rest = log.rows();
    while (rest > 1 && std::fabs(q2[rest - 1] - q2[rest - 2]) / Ts < deg2rad(0.5)) --rest;
    CHECK(t[rest] <= 3.7 + plant);
    CHECK(f.min_sigma_P > 1.0);
    const double s0 = log.col("sigma_S")[0];
    CHECK(s0 >= 0.14);
    CHECK(s0 <= 0.16);
  }
}

TEST_CASE("without a predictor: quiet at 0.04 s while following, a sustained oscillation at 0.052 s") {
  const test::LogTable at40 = simulate("paper-sec5", 0.040, 0.0);
  const test::LogTable at52 = simulate("paper-sec5", 0.052, 0.0);
  const double u40 = rad2deg(max_abs_u_from(at40, 15.0));
  const double u52 = rad2deg(max_abs_u_from(at52, 15.0));
  MESSAGE("no predictor, max |u| from 15 s: " << u40 << " deg/s at 0.040 s, " << u52 << " deg/s at 0.052 s");
  CHECK(u40 < 1.0);
  CHECK(u52 > 10.0);
  CHECK(executed(at52, 0.052).violations == 0);  // oscillating, but inside the limits
  // The predictor with the model right removes it: the 0.052 s plant then runs the undelayed loop.
  CHECK(rad2deg(max_abs_u_from(simulate("paper-sec5", 0.052), 15.0)) < 1.0);
}
