// The built-in scenarios: well-formed registry entries, analytic rates that are
// the derivative of the reference, and runs that honour constraints (4) throughout.
#include "scenarios.hpp"
#include "simulate.hpp"

#include "cms/core/kinematics.hpp"

#include <doctest/doctest.h>

#include <bit>
#include <cmath>
#include <set>
#include <string>

using namespace cms;

namespace {

app::RunFigures run(const app::Scenario& s, bool compensation, core::ScalingPolicy policy) {
  app::SimulationSetup setup;
  setup.cfg = core::paper_default();
  setup.cfg.ik.compensate_locked = compensation;
  setup.cfg.ik.scaling = policy;
  setup.q_start_rad = s.start_q();
  const app::ScenarioReference ref(s, core::task_value(setup.cfg.robot, setup.q_start_rad));
  setup.reference = &ref;
  setup.duration_s = s.default_duration_s;
  return app::simulate(setup, nullptr);
}

}  // namespace

TEST_CASE("registry entries are well formed and start on r(start pose)") {
  const core::ControllerConfig cfg = core::paper_default();
  std::set<std::string> names;
  for (const app::Scenario& s : app::scenarios()) {
    CAPTURE(std::string(s.name));
    CHECK(names.insert(std::string(s.name)).second);
    CHECK(app::find_scenario(s.name) == &s);
    CHECK_FALSE(s.description.empty());
    CHECK(s.description.find('\n') == std::string_view::npos);
    CHECK(s.default_duration_s > 0.0);
    const core::Vec6 q = s.start_q();
    for (int i = 0; i < core::kJoints; ++i) {
      CHECK(q(i) >= cfg.robot.q_min_rad(i));
      CHECK(q(i) <= cfg.robot.q_max_rad(i));
    }
    const core::Vec6 r0 = core::task_value(cfg.robot, q);
    const app::RefSample at0 = s.generate(r0, 0.0);
    CHECK(at0.valid);
    CHECK((at0.r_d - r0).cwiseAbs().maxCoeff() < 1e-12);
  }
  CHECK(app::find_scenario("no-such-scenario") == nullptr);
  CHECK(names.count("paper-sec5") == 1);
}

TEST_CASE("analytic reference rates equal the derivative of the reference") {
  const core::ControllerConfig cfg = core::paper_default();
  constexpr double kH = 1e-6;
  for (const app::Scenario& s : app::scenarios()) {
    CAPTURE(std::string(s.name));
    const core::Vec6 r0 = core::task_value(cfg.robot, s.start_q());
    // An irregular grid that never lands within kH of a step.
    for (double t = 0.05; t < s.default_duration_s; t += 0.37) {
      CAPTURE(t);
      const core::Vec6 fd = (s.generate(r0, t + kH).r_d - s.generate(r0, t - kH).r_d) / (2.0 * kH);
      const core::Vec6 rate = s.generate(r0, t).rd_dot;
      CHECK((fd - rate).cwiseAbs().maxCoeff() < 1e-6);
    }
  }
}

TEST_CASE("every scenario honours the constraints, with either policy and compensation on or off") {
  for (const app::Scenario& s : app::scenarios()) {
    for (const bool comp : {true, false}) {
      for (const core::ScalingPolicy policy :
           {core::ScalingPolicy::IncrementScaling, core::ScalingPolicy::ClosestPoint}) {
        CAPTURE(std::string(s.name));
        CAPTURE(comp);
        CAPTURE(static_cast<int>(policy));
        const app::RunFigures f = run(s, comp, policy);
        CHECK(f.cycles == app::cycle_count(s.default_duration_s, core::paper_default().ik.Ts_s));
        CHECK(f.violations.position == 0);
        CHECK(f.violations.velocity == 0);
        CHECK(f.violations.acceleration == 0);
        CHECK(f.ref_rejected_samples == 0);
      }
    }
  }
}

TEST_CASE("the descriptions tell the truth: inside the limits, or beyond them") {
  const auto inc = core::ScalingPolicy::IncrementScaling;
  auto scaled = [](const app::RunFigures& f) {
    return f.status_bit_cycles[static_cast<std::size_t>(std::countr_zero(core::Status{core::kVelocityScaled}))];
  };
  // Inside all limits: the IK never scales and the primary task is tracked.
  for (const char* name : {"sine-alpha", "sine-pitch"}) {
    CAPTURE(name);
    const app::RunFigures f = run(*app::find_scenario(name), true, inc);
    CHECK(scaled(f) == 0);
    CHECK(core::rad2deg(f.max_primary_error_rad) < 0.05);
  }
  // Inside the speed/acceleration limits but reaching a joint limit: locks, primary task kept.
  for (const char* name : {"sine-R", "sine-z"}) {
    CAPTURE(name);
    const app::RunFigures f = run(*app::find_scenario(name), true, inc);
    CHECK_FALSE(f.lock_events.empty());
    CHECK(core::rad2deg(f.max_primary_error_rad) < 0.05);
  }
  // Beyond A4's limits: Fig. 3 scaling is at work.
  for (const char* name : {"sine-roll", "sine-yaw"}) {
    CAPTURE(name);
    CHECK(scaled(run(*app::find_scenario(name), true, inc)) > 0);
  }
}
