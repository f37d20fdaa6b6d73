// Unit tests of SimDrive against independent oracles: the ideal integrator, closed-form
// and independently interpolated delayed trajectories, and the documented fault texts.
#include "cms/hal/sim_drive.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <vector>

using namespace cms;
using core::Vec6;
using hal::DriveFault;
using hal::IoResult;
using hal::JointMeasurement;
using hal::SimDrive;
using hal::SimDriveConfig;

namespace {

const core::ControllerConfig kCfg = core::paper_default();
const double kTs = kCfg.ik.Ts_s;
const Vec6 kQ0 = core::paper_q0();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

SimDriveConfig config_with_delay(double delay_s, const Vec6& q_start = kQ0) {
  SimDriveConfig c = hal::sim_drive_config(kCfg, q_start);
  c.delay_s = delay_s;
  return c;
}

bool bit_equal(const Vec6& a, const Vec6& b) {
  return std::memcmp(a.data(), b.data(), sizeof(double) * core::kJoints) == 0;
}

std::string reason(const SimDrive& d) { return std::string(d.fault().reason.data()); }

__attribute__((format(printf, 1, 2))) std::string fmt(const char* f, ...) {
  char buf[256];
  va_list args;
  va_start(args, f);
  std::vsnprintf(buf, sizeof buf, f, args);
  va_end(args);
  return std::string(buf);
}

//! A random velocity command that stays well inside qd_max and wanders around
//! q0 (pulled back with a 0.5 s time constant), so no protection ever trips.
Vec6 random_command(std::mt19937_64& rng, const Vec6& q) {
  std::uniform_real_distribution<double> d(-0.6, 0.6);
  Vec6 u;
  for (int i = 0; i < core::kJoints; ++i) {
    const double qd = kCfg.robot.qd_max_rad_s(i);
    u(i) = std::clamp(d(rng) * qd - 2.0 * (q(i) - kQ0(i)), -0.9 * qd, 0.9 * qd);
  }
  return u;
}

//! Independent plant oracle: the targets as samples at t_j = j Ts joined by
//! straight lines, evaluated at time t by searching the segment in time.
Vec6 interpolate(const std::vector<Vec6>& targets, double t) {
  if (t <= 0.0) return targets.front();
  std::size_t j = 1;
  while (static_cast<double>(j) * kTs < t) ++j;
  REQUIRE(j < targets.size());
  const double t0 = static_cast<double>(j - 1) * kTs;
  const double w = (t - t0) / kTs;
  return (1.0 - w) * targets[j - 1] + w * targets[j];
}

//! Runs `cycles` random cycles and checks every measurement against interpolate().
void check_random_against_interpolation(double delay_s, int cycles, std::uint64_t seed) {
  CAPTURE(delay_s);
  SimDrive d(config_with_delay(delay_s));
  REQUIRE(d.enable() == IoResult::Ok);
  std::mt19937_64 rng(seed);
  std::vector<Vec6> targets{kQ0};  // targets[j] = target_j, target_0 = start
  Vec6 target = kQ0;
  JointMeasurement m;
  double worst = 0.0;
  for (int k = 0; k < cycles; ++k) {
    CAPTURE(k);
    REQUIRE(d.read(m) == IoResult::Ok);
    const Vec6 expected = interpolate(targets, static_cast<double>(k) * kTs - delay_s);
    worst = std::max(worst, (m.q_rad - expected).cwiseAbs().maxCoeff());
    REQUIRE((m.q_rad - expected).cwiseAbs().maxCoeff() <= 1e-12);
    target = target + kTs * random_command(rng, target);
    targets.push_back(target);
    REQUIRE(d.write(target) == IoResult::Ok);
  }
  MESSAGE("delay " << delay_s << " s: worst deviation " << worst << " rad");
}

}  // namespace

TEST_CASE("enable: cycle 0 measures the start position") {
  SimDrive d(config_with_delay(SimDriveConfig{}.delay_s));
  CHECK_FALSE(d.faulted());
  CHECK(d.fault().code == DriveFault::None);
  REQUIRE(d.enable() == IoResult::Ok);
  CHECK(d.enable() == IoResult::Ok);  // idempotent: no reset of the history
  JointMeasurement m;
  REQUIRE(d.read(m) == IoResult::Ok);
  CHECK(m.cycle == 0);
  CHECK(m.valid == core::kAllJoints);
  CHECK(bit_equal(m.q_rad, kQ0));
}

TEST_CASE("delay 0: a loop over SimDrive is bit-exactly the ideal integrator (1)") {
  SimDrive d(config_with_delay(0.0));
  REQUIRE(d.enable() == IoResult::Ok);
  std::mt19937_64 rng(42);
  Vec6 q_model = kQ0;  // q_{k+1} = q_k + Ts u_k
  Vec6 target = kQ0;   // the loop's own target_k
  JointMeasurement m;
  constexpr int kCycles = 2000;
  for (int k = 0; k < kCycles; ++k) {
    CAPTURE(k);
    REQUIRE(d.read(m) == IoResult::Ok);
    REQUIRE(m.cycle == static_cast<std::uint64_t>(k));
    REQUIRE(bit_equal(m.q_rad, q_model));
    REQUIRE(bit_equal(m.q_rad, target));
    const Vec6 u = random_command(rng, m.q_rad);
    q_model = q_model + kTs * u;
    target = target + kTs * u;
    REQUIRE(d.write(target) == IoResult::Ok);
  }
  const hal::DriveStats s = d.stats();
  CHECK(s.reads == static_cast<std::uint64_t>(kCycles));
  CHECK(s.writes == static_cast<std::uint64_t>(kCycles));
  CHECK(s.errors == 0);
  CHECK(s.protection_faults == 0);
}

TEST_CASE("structural delay: a constant-velocity ramp is seen shifted by the delay") {
  const double delay = SimDriveConfig{}.delay_s;  // paper Sec. II, 3.33 cycles
  Vec6 sign;
  sign << 1, 1, -1, 1, 1, -1;  // towards the middle of each range from q0
  const Vec6 v = 0.3 * kCfg.robot.qd_max_rad_s.cwiseProduct(sign);
  SimDrive d(config_with_delay(delay));
  REQUIRE(d.enable() == IoResult::Ok);
  JointMeasurement m;
  for (int k = 0; k < 100; ++k) {
    CAPTURE(k);
    REQUIRE(d.read(m) == IoResult::Ok);
    const double t_seen = std::max(0.0, static_cast<double>(k) * kTs - delay);
    const Vec6 expected = kQ0 + t_seen * v;
    REQUIRE((m.q_rad - expected).cwiseAbs().maxCoeff() <= 1e-12);
    if (static_cast<double>(k) * kTs <= delay) {
      REQUIRE(bit_equal(m.q_rad, kQ0));  // nothing executed yet
    }
    REQUIRE(d.write(kQ0 + (static_cast<double>(k + 1) * kTs) * v) == IoResult::Ok);
  }
}

TEST_CASE("structural delay: random targets match an independent interpolation") {
  const double delay = SimDriveConfig{}.delay_s;
  check_random_against_interpolation(delay, 600, 1);
  check_random_against_interpolation(0.25 * kTs, 300, 2);   // less than a period
  check_random_against_interpolation(1.04 * kTs, 300, 3);   // just over one period
  check_random_against_interpolation(41.67 * kTs, 400, 4);  // ~0.5 s
  // Longest delay that fits, with a fraction: the ring wraps several times.
  check_random_against_interpolation((static_cast<double>(hal::kSimMaxDelayCycles) - 0.5) * kTs,
                                     600, 5);
}

TEST_CASE("structural delay: a whole number of periods returns old targets untouched") {
  // The second is not a whole number in binary; it is snapped to 3 periods.
  for (const double delay : {3.0 * kTs, 3.0 * kTs * (1.0 + 1e-13)}) {
    CAPTURE(delay);
    SimDrive d(config_with_delay(delay));
    REQUIRE(d.enable() == IoResult::Ok);
    std::mt19937_64 rng(9);
    std::vector<Vec6> targets{kQ0};
    JointMeasurement m;
    for (std::size_t k = 0; k < 200; ++k) {
      CAPTURE(k);
      REQUIRE(d.read(m) == IoResult::Ok);
      REQUIRE(bit_equal(m.q_rad, k < 3 ? kQ0 : targets[k - 3]));
      targets.push_back(targets.back() + kTs * random_command(rng, targets.back()));
      REQUIRE(d.write(targets.back()) == IoResult::Ok);
    }
  }
}

TEST_CASE("quantisation: measurements are the nearest multiple of the quantum") {
  constexpr double kQuantum = 1e-3;
  SUBCASE("fixed values round to nearest, halves away from the boundary") {
    Vec6 q_start;
    q_start << 0.00049, -1.00051, -0.00051, -0.0014, 0.0, 0.0123456;
    Vec6 expected;
    expected << 0.0, -1.001, -0.001, -0.001, 0.0, 0.012;
    SimDriveConfig c = config_with_delay(0.0, q_start);
    c.quantum_rad = kQuantum;
    SimDrive d(c);
    REQUIRE(d.enable() == IoResult::Ok);
    JointMeasurement m;
    REQUIRE(d.read(m) == IoResult::Ok);
    CHECK((m.q_rad - expected).cwiseAbs().maxCoeff() <= 1e-15);
  }
  SUBCASE("along a delayed random run") {
    SimDriveConfig c = config_with_delay(SimDriveConfig{}.delay_s);
    c.quantum_rad = kQuantum;
    SimDrive d(c);
    REQUIRE(d.enable() == IoResult::Ok);
    std::mt19937_64 rng(11);
    Vec6 target = kQ0;
    JointMeasurement m;
    for (int k = 0; k < 500; ++k) {
      CAPTURE(k);
      const Vec6 exact = d.plant_position_rad();
      REQUIRE(d.read(m) == IoResult::Ok);
      for (int i = 0; i < core::kJoints; ++i) {
        const double n = m.q_rad(i) / kQuantum;
        REQUIRE(std::fabs(n - std::round(n)) <= 1e-9);                      // on the grid
        REQUIRE(std::fabs(m.q_rad(i) - exact(i)) <= 0.5 * kQuantum + 1e-15);  // nearest
      }
      target = target + kTs * random_command(rng, target);
      REQUIRE(d.write(target) == IoResult::Ok);
    }
  }
}

TEST_CASE("protection: target beyond q_max faults with joint, value, limit and cycle") {
  const double q_max = kCfg.robot.q_max_rad(1);
  const double step = core::deg2rad(0.3);
  Vec6 start = kQ0;
  start(1) = q_max - core::deg2rad(1.0);
  SimDrive d(config_with_delay(0.0, start));
  REQUIRE(d.enable() == IoResult::Ok);
  JointMeasurement m;
  Vec6 target = start;
  for (int k = 0; k < 3; ++k) {
    REQUIRE(d.read(m) == IoResult::Ok);
    target(1) = start(1) + static_cast<double>(k + 1) * step;
    REQUIRE(d.write(target) == IoResult::Ok);
  }
  REQUIRE(d.read(m) == IoResult::Ok);
  const Vec6 before = d.plant_position_rad();
  target(1) = start(1) + 4.0 * step;  // 0.2 deg beyond
  CHECK(d.write(target) == IoResult::Error);
  REQUIRE(d.faulted());
  CHECK(d.fault().code == DriveFault::TargetBeyondLimit);
  CHECK(d.fault().joint == 2);
  CHECK(reason(d) == fmt("joint 2: target %.2f deg beyond q_max %.2f deg (by 0.2 deg) at cycle 3",
                         core::rad2deg(target(1)), core::rad2deg(q_max)));
  CHECK(std::string(hal::to_string(d.fault().code)) == "target_beyond_limit");
  MESSAGE(reason(d));

  // Latched: nothing moves any more, every call is refused.
  CHECK(d.read(m) == IoResult::Error);
  CHECK(m.valid == 0);
  CHECK(d.write(start) == IoResult::Error);
  CHECK(d.enable() == IoResult::Error);
  CHECK(bit_equal(d.plant_position_rad(), before));
  CHECK(d.cycle() == 3);
  const hal::DriveStats s = d.stats();
  CHECK(s.writes == 3);
  CHECK(s.protection_faults == 1);
  CHECK(s.errors == 4);
}

TEST_CASE("protection: a target on the limit, or within the tolerance, is accepted") {
  const double q_max = kCfg.robot.q_max_rad(1);
  const double tol = SimDriveConfig{}.protection_tolerance_rad;
  Vec6 start = kQ0;
  start(1) = q_max - core::deg2rad(0.3);
  SimDrive d(config_with_delay(0.0, start));
  REQUIRE(d.enable() == IoResult::Ok);
  JointMeasurement m;
  Vec6 target = start;
  target(1) = q_max;
  REQUIRE(d.read(m) == IoResult::Ok);
  CHECK(d.write(target) == IoResult::Ok);
  target(1) = q_max + 0.5 * tol;
  REQUIRE(d.read(m) == IoResult::Ok);
  CHECK(d.write(target) == IoResult::Ok);
  target(1) = q_max + 2.0 * tol;
  REQUIRE(d.read(m) == IoResult::Ok);
  CHECK(d.write(target) == IoResult::Error);
  CHECK(d.fault().code == DriveFault::TargetBeyondLimit);
  CHECK(d.fault().joint == 2);
}

TEST_CASE("protection: target beyond q_min") {
  const double q_min = kCfg.robot.q_min_rad(2);
  Vec6 start = kQ0;
  start(2) = q_min + core::deg2rad(0.5);
  SimDrive d(config_with_delay(SimDriveConfig{}.delay_s, start));
  REQUIRE(d.enable() == IoResult::Ok);
  JointMeasurement m;
  for (int k = 0; k < 5; ++k) {  // hold, so the fault's cycle is not 0 by accident
    REQUIRE(d.read(m) == IoResult::Ok);
    REQUIRE(d.write(start) == IoResult::Ok);
  }
  REQUIRE(d.read(m) == IoResult::Ok);
  Vec6 target = start;
  target(2) = q_min - core::deg2rad(0.25);
  CHECK(d.write(target) == IoResult::Error);
  CHECK(d.fault().code == DriveFault::TargetBeyondLimit);
  CHECK(d.fault().joint == 3);
  CHECK(reason(d) == fmt("joint 3: target %.2f deg beyond q_min %.2f deg (by 0.25 deg) at cycle 5",
                         core::rad2deg(target(2)), core::rad2deg(q_min)));
  MESSAGE(reason(d));
}

TEST_CASE("protection: a step faster than qd_max faults, exactly Ts*qd_max passes") {
  const double qd = kCfg.robot.qd_max_rad_s(5);
  SimDrive d(config_with_delay(SimDriveConfig{}.delay_s));
  REQUIRE(d.enable() == IoResult::Ok);
  JointMeasurement m;
  Vec6 target = kQ0;
  for (int k = 0; k < 2; ++k) {
    REQUIRE(d.read(m) == IoResult::Ok);
    target(5) += kTs * qd;
    REQUIRE(d.write(target) == IoResult::Ok);
  }
  REQUIRE(d.read(m) == IoResult::Ok);
  const double step = 1.05 * kTs * qd;
  target(5) += step;
  CHECK(d.write(target) == IoResult::Error);
  CHECK(d.fault().code == DriveFault::TargetTooFast);
  CHECK(d.fault().joint == 6);
  CHECK(reason(d) == fmt("joint 6: step %.3f deg = %.2f deg/s beyond qd_max %.2f deg/s at cycle 2",
                         core::rad2deg(step), core::rad2deg(1.05 * qd), core::rad2deg(qd)));
  CHECK(d.stats().protection_faults == 1);
  MESSAGE(reason(d));
}

TEST_CASE("protection: non-finite targets fault, ahead of any other violation") {
  SUBCASE("NaN") {
    SimDrive d(config_with_delay(0.0));
    REQUIRE(d.enable() == IoResult::Ok);
    JointMeasurement m;
    REQUIRE(d.read(m) == IoResult::Ok);
    REQUIRE(d.write(kQ0) == IoResult::Ok);
    REQUIRE(d.read(m) == IoResult::Ok);
    Vec6 target = kQ0;
    target(3) = kNaN;
    CHECK(d.write(target) == IoResult::Error);
    CHECK(d.fault().code == DriveFault::NonFiniteTarget);
    CHECK(d.fault().joint == 4);
    CHECK(reason(d) == "joint 4: non-finite target nan at cycle 1");
    CHECK(bit_equal(d.plant_position_rad(), kQ0));
  }
  SUBCASE("inf") {
    SimDrive d(config_with_delay(0.0));
    REQUIRE(d.enable() == IoResult::Ok);
    Vec6 target = kQ0;
    target(0) = -std::numeric_limits<double>::infinity();
    CHECK(d.write(target) == IoResult::Error);
    CHECK(d.fault().joint == 1);
    CHECK(reason(d) == "joint 1: non-finite target -inf at cycle 0");
  }
  SUBCASE("NaN on joint 5 wins over a range violation on joint 1") {
    SimDrive d(config_with_delay(0.0));
    REQUIRE(d.enable() == IoResult::Ok);
    Vec6 target = kQ0;
    target(0) = kCfg.robot.q_max_rad(0) + 1.0;
    target(4) = kNaN;
    CHECK(d.write(target) == IoResult::Error);
    CHECK(d.fault().code == DriveFault::NonFiniteTarget);
    CHECK(d.fault().joint == 5);
  }
}

TEST_CASE("fault injection at cycle N") {
  constexpr std::int64_t kN = 7;
  SimDriveConfig c = config_with_delay(SimDriveConfig{}.delay_s);
  c.fault_at_cycle = kN;
  SimDrive d(c);
  REQUIRE(d.enable() == IoResult::Ok);
  JointMeasurement m;
  for (std::int64_t k = 0; k < kN; ++k) {
    REQUIRE(d.read(m) == IoResult::Ok);
    REQUIRE(d.write(kQ0) == IoResult::Ok);
  }
  CHECK_FALSE(d.faulted());
  CHECK(d.read(m) == IoResult::Error);
  CHECK(m.cycle == 7);
  REQUIRE(d.faulted());
  CHECK(d.fault().code == DriveFault::Injected);
  CHECK(d.fault().joint == 0);
  CHECK(reason(d) == "injected fault at cycle 7");
  CHECK(d.write(kQ0) == IoResult::Error);
  CHECK(d.stats().writes == 7);
  CHECK(d.stats().protection_faults == 0);
}

TEST_CASE("missing measurements: per-joint validity inside the window only") {
  constexpr std::int64_t kFrom = 5;
  constexpr std::int64_t kCount = 3;
  SUBCASE("some joints lost: Ok, their bits clear and NaN in their slots") {
    SimDriveConfig c = config_with_delay(0.0);
    c.missing_from_cycle = kFrom;
    c.missing_count = kCount;
    c.missing_mask = 0b000110;  // joints 2 and 3
    SimDrive d(c);
    REQUIRE(d.enable() == IoResult::Ok);
    std::mt19937_64 rng(3);
    Vec6 target = kQ0;
    JointMeasurement m;
    for (std::int64_t k = 0; k < 12; ++k) {
      CAPTURE(k);
      const bool lost = k >= kFrom && k < kFrom + kCount;
      REQUIRE(d.read(m) == IoResult::Ok);
      CHECK(m.valid == (lost ? 0b111001 : core::kAllJoints));
      for (int i = 0; i < core::kJoints; ++i) {
        if (core::has_joint(m.valid, i)) {
          CHECK(m.q_rad(i) == target(i));
        } else {
          CHECK(std::isnan(m.q_rad(i)));
        }
      }
      target = target + kTs * random_command(rng, target);
      REQUIRE(d.write(target) == IoResult::Ok);
    }
    CHECK(d.stats().missing_measurements == static_cast<std::uint64_t>(kCount));
    CHECK(d.stats().would_block == 0);
    CHECK_FALSE(d.faulted());
  }
  SUBCASE("all joints lost: WouldBlock, the drive stays healthy and keeps cycling") {
    SimDriveConfig c = config_with_delay(SimDriveConfig{}.delay_s);
    c.missing_from_cycle = kFrom;
    c.missing_count = kCount;
    SimDrive d(c);
    REQUIRE(d.enable() == IoResult::Ok);
    JointMeasurement m;
    for (std::int64_t k = 0; k < 12; ++k) {
      CAPTURE(k);
      const bool lost = k >= kFrom && k < kFrom + kCount;
      CHECK(d.read(m) == (lost ? IoResult::WouldBlock : IoResult::Ok));
      CHECK(m.valid == (lost ? 0 : core::kAllJoints));
      CHECK(m.cycle == static_cast<std::uint64_t>(k));
      REQUIRE(d.write(kQ0) == IoResult::Ok);
    }
    CHECK(d.stats().missing_measurements == static_cast<std::uint64_t>(kCount));
    CHECK(d.stats().would_block == static_cast<std::uint64_t>(kCount));
    CHECK(d.stats().reads == 12);
  }
}

TEST_CASE("read or write before enable() is refused and latched") {
  SUBCASE("read") {
    SimDrive d(config_with_delay(0.0));
    JointMeasurement m;
    CHECK(d.read(m) == IoResult::Error);
    CHECK(m.valid == 0);
    CHECK(d.fault().code == DriveFault::NotEnabled);
    CHECK(reason(d) == "read() before enable()");
    CHECK(d.faulted());
    CHECK(d.enable() == IoResult::Error);
  }
  SUBCASE("write") {
    SimDrive d(config_with_delay(0.0));
    CHECK(d.write(kQ0) == IoResult::Error);
    CHECK(d.fault().code == DriveFault::NotEnabled);
    CHECK(reason(d) == "write() before enable()");
    CHECK(d.stats().writes == 0);
  }
}

TEST_CASE("disable: the arm holds where it is and targets are refused") {
  Vec6 sign;
  sign << 1, 1, -1, 1, 1, -1;
  const Vec6 v = 0.3 * kCfg.robot.qd_max_rad_s.cwiseProduct(sign);
  SimDrive d(config_with_delay(SimDriveConfig{}.delay_s));
  REQUIRE(d.enable() == IoResult::Ok);
  JointMeasurement m;
  for (int k = 0; k < 20; ++k) {
    REQUIRE(d.read(m) == IoResult::Ok);
    REQUIRE(d.write(kQ0 + (static_cast<double>(k + 1) * kTs) * v) == IoResult::Ok);
  }
  const Vec6 here = d.plant_position_rad();
  d.disable();
  for (int n = 0; n < 3; ++n) {
    REQUIRE(d.read(m) == IoResult::Ok);  // encoders still report
    CHECK(bit_equal(m.q_rad, here));
    CHECK(m.cycle == 20);
  }
  CHECK(d.write(here) == IoResult::Error);
  CHECK(d.fault().code == DriveFault::NotEnabled);
  CHECK(reason(d) == "write() after disable() at cycle 20");
}

TEST_CASE("disable then enable resumes from the held position without a jump") {
  SimDrive d(config_with_delay(SimDriveConfig{}.delay_s));
  REQUIRE(d.enable() == IoResult::Ok);
  JointMeasurement m;
  Vec6 target = kQ0;
  std::mt19937_64 rng(5);
  for (int k = 0; k < 10; ++k) {
    REQUIRE(d.read(m) == IoResult::Ok);
    target = target + kTs * random_command(rng, target);
    REQUIRE(d.write(target) == IoResult::Ok);
  }
  d.disable();
  const Vec6 here = d.plant_position_rad();
  REQUIRE(d.enable() == IoResult::Ok);
  for (int k = 0; k < 5; ++k) {
    REQUIRE(d.read(m) == IoResult::Ok);
    CHECK(bit_equal(m.q_rad, here));
    REQUIRE(d.write(here) == IoResult::Ok);
  }
}

TEST_CASE("validate: configurations the drive cannot honour are rejected with a reason") {
  char why[hal::kFaultReasonSize];
  SimDriveConfig ok = config_with_delay(SimDriveConfig{}.delay_s);
  CHECK(SimDrive::validate(ok, why, sizeof why));
  CHECK(std::string(why).empty());

  SimDriveConfig c = ok;
  c.delay_s = static_cast<double>(hal::kSimMaxDelayCycles) * kTs;
  CHECK(SimDrive::validate(c, why, sizeof why));
  c.delay_s = static_cast<double>(hal::kSimMaxDelayCycles + 1) * kTs;
  CHECK_FALSE(SimDrive::validate(c, why, sizeof why));
  CHECK(std::string(why).find("target history") != std::string::npos);
  MESSAGE(why);

  c = ok;
  c.Ts_s = 0.0;
  CHECK_FALSE(SimDrive::validate(c, why, sizeof why));
  c = ok;
  c.delay_s = -kTs;
  CHECK_FALSE(SimDrive::validate(c, why, sizeof why));
  c = ok;
  c.quantum_rad = kNaN;
  CHECK_FALSE(SimDrive::validate(c, why, sizeof why));
  c = ok;
  c.missing_count = -1;
  CHECK_FALSE(SimDrive::validate(c, why, sizeof why));
  c = ok;
  c.q_start_rad(1) = kCfg.robot.q_max_rad(1) + 0.1;
  CHECK_FALSE(SimDrive::validate(c, why, sizeof why));
  CHECK(std::string(why).rfind("joint 2: q_start", 0) == 0);

  SimDrive d(c);
  CHECK(d.faulted());
  CHECK(d.fault().code == DriveFault::InvalidConfig);
  CHECK(reason(d).rfind("invalid config: joint 2: q_start", 0) == 0);
  CHECK(d.enable() == IoResult::Error);
  MESSAGE(reason(d));
}

TEST_CASE("to_string names every fault") {
  CHECK(std::string(hal::to_string(DriveFault::None)) == "none");
  CHECK(std::string(hal::to_string(DriveFault::TargetTooFast)) == "target_too_fast");
  CHECK(std::string(hal::to_string(DriveFault::NonFiniteTarget)) == "non_finite_target");
  CHECK(std::string(hal::to_string(DriveFault::Injected)) == "injected");
  CHECK(std::string(hal::to_string(DriveFault::NotEnabled)) == "not_enabled");
  CHECK(std::string(hal::to_string(DriveFault::Communication)) == "communication");
  CHECK(std::string(hal::to_string(DriveFault::InvalidConfig)) == "invalid_config");
  CHECK(std::string(hal::to_string(static_cast<DriveFault>(200))) == "unknown");
}
