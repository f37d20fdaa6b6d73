// Locked-joint compensation, eq. (10), shown to matter: lock-demo run with and
// without it, the peak task-velocity disturbance while the locked joint brakes.
#include "simulate_command.hpp"

#include "log_table.hpp"
#include "temp_dir.hpp"

#include "cms/core/robot_model.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <string>

using namespace cms;

namespace {

struct Disturbance {
  double onset_s = -1.0;
  double rest_s = -1.0;
  double min_sigma_T = 1e9;
  double primary_rad_s = 0.0;    //!< peak |roll_dot - roll_d_dot|, |pitch_dot - pitch_d_dot|
  double secondary_m_s = 0.0;    //!< peak |(R, R alpha, z)_dot - desired| (Euclidean)
  double yaw_rad_s = 0.0;
};

//! Peaks of |r_dot - rd_dot| from the log (finite differences of r), between
//! the first locked cycle and the cycle the locked joint is at rest.
Disturbance measure(bool compensation) {
  test::TempDir dir(compensation ? "lockc" : "lockn");
  app::SimulateOptions o;
  o.scenario = "lock-demo";
  o.compensation = compensation;
  o.quiet = true;
  o.log_file = dir.file("log.csv");
  o.summary_file = dir.file("summary.json");
  const app::CommandResult r = app::run_simulate_command(o);
  REQUIRE_MESSAGE(r.exit_code == app::kExitOk, r.error);
  const test::LogTable log = test::LogTable::parse(test::read_file(o.log_file));
  const double Ts = core::paper_default().ik.Ts_s;
  const auto& t = log.col("t_s");
  const auto& mask = log.col("locked_mask");
  Disturbance d;
  int locked_joint = -1;
  for (std::size_t k = 0; k + 1 < t.size(); ++k) {
    if (d.onset_s < 0.0 && mask[k] != 0.0) {
      d.onset_s = t[k];
      for (int j = 0; j < 6; ++j) {
        if ((static_cast<unsigned>(mask[k]) >> j) & 1U) locked_joint = j + 1;
      }
    }
    if (d.onset_s < 0.0 || d.rest_s >= 0.0) continue;
    d.min_sigma_T = std::min(d.min_sigma_T, log.col("sigma_T")[k]);
    auto rate = [&](const char* c) { return (log.col(c)[k + 1] - log.col(c)[k]) / Ts; };
    auto rate_d = [&](const char* c) { return (log.col(c)[k + 1] - log.col(c)[k]) / Ts; };
    const double R = log.col("r_R_m")[k];
    const double eR = rate("r_R_m") - rate_d("rd_R_m");
    const double eA = R * (rate("r_alpha_rad") - rate_d("rd_alpha_rad"));
    const double eZ = rate("r_z_m") - rate_d("rd_z_m");
    d.secondary_m_s = std::max(d.secondary_m_s, std::sqrt(eR * eR + eA * eA + eZ * eZ));
    d.primary_rad_s = std::max({d.primary_rad_s, std::fabs(rate("r_roll_rad") - rate_d("rd_roll_rad")),
                                std::fabs(rate("r_pitch_rad") - rate_d("rd_pitch_rad"))});
    d.yaw_rad_s = std::max(d.yaw_rad_s, std::fabs(rate("r_yaw_rad") - rate_d("rd_yaw_rad")));
    std::string u = "u";  // built in steps: GCC 12 -Wrestrict misfires on "u" + std::string
    u += std::to_string(locked_joint);
    u += "_rad_s";
    if (std::fabs(log.col(u)[k]) < 1e-4) d.rest_s = t[k];
  }
  return d;
}

}  // namespace

TEST_CASE("lock-demo: with eq. (10) the primary task survives the braking of a locked joint") {
  const Disturbance with = measure(true);
  const Disturbance without = measure(false);
  MESSAGE("lock onset " << with.onset_s << " s, locked joint at rest " << with.rest_s << " s, min sigma_T "
                        << with.min_sigma_T);
  MESSAGE("peak primary (roll/pitch) rate disturbance: " << with.primary_rad_s << " rad/s with eq. (10), "
                                                          << without.primary_rad_s << " rad/s without");
  MESSAGE("peak secondary (R, R*alpha, z) rate disturbance: " << with.secondary_m_s << " m/s with, "
                                                               << without.secondary_m_s << " m/s without");
  MESSAGE("peak yaw rate disturbance: " << with.yaw_rad_s << " rad/s with, " << without.yaw_rad_s << " rad/s without");
  REQUIRE(with.onset_s > 0.0);
  CHECK(with.onset_s == without.onset_s);
  // Away from singularities: sigma_T stays well above eps throughout the lock.
  CHECK(with.min_sigma_T > 2.0 * core::paper_default().ik.epsilon);
  // The effect: the primary task is kept (it is exactly realisable with 5
  // joints), and without compensation it is visibly disturbed.
  CHECK(with.primary_rad_s < 0.1 * without.primary_rad_s);
  CHECK(without.primary_rad_s > 0.05);
  CHECK(with.yaw_rad_s < without.yaw_rad_s);
}
