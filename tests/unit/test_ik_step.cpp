// Unit tests of the IK cycle: scaling cases, locking, compensation (eq. 10).
#include "cms/core/ik_step.hpp"

#include <doctest/doctest.h>

using namespace cms::core;

TEST_CASE("placeholder: the Section V start is nominal") {
  const ControllerConfig cfg = paper_default();
  IkState st;
  const Vec6 q0 = paper_q0();
  IkInput in{q0, Vec6::Zero(), task_value(cfg.robot, q0), Vec6::Zero(), true};
  const IkOutput out = ik_step(cfg, in, st);
  CHECK(out.diag.status == kStatusOk);
}
