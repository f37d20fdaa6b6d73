// Fuzz target: the configuration loader (docs/config.md) on any text: a rejection says
// "config SOURCE: reason"; an accepted file validates, round-trips exactly and drives a safe IK step.
#include "fuzz_support.hpp"

#include "config_file.hpp"

#include "cms/core/ik_step.hpp"
#include "cms/core/kinematics.hpp"

#include <cmath>
#include <string>
#include <string_view>

using namespace cms::app;
using namespace cms::core;

namespace {

//! One IK cycle from the middle of the joint range with the loaded configuration:
//! whatever validate() accepts must give a finite command inside (4) b-c.
void check_ik(const ControllerConfig& cfg) {
  const RobotModel& m = cfg.robot;
  const Vec6 q = 0.5 * (m.q_min_rad + m.q_max_rad);
  IkState st;
  IkInput in{q, Vec6::Zero(), task_value(m, q) + Vec6::Constant(0.1), Vec6::Constant(0.5), true};
  const IkOutput out = ik_step(cfg, in, st);
  CMS_FUZZ_CHECK(out.u_rad_s.allFinite(), "an accepted configuration gives a finite command");
  for (int i = 0; i < kJoints; ++i) {
    const double vmax = m.qd_max_rad_s(i);
    const double dmax = cfg.ik.Ts_s * m.qdd_max_rad_s2(i);
    CMS_FUZZ_CHECK(std::fabs(out.u_rad_s(i)) <= vmax * (1 + 1e-12), "|u| <= qd_max with an accepted configuration");
    CMS_FUZZ_CHECK(std::fabs(out.u_rad_s(i)) <= dmax * (1 + 1e-12),
                   "|u - 0| <= Ts qdd_max with an accepted configuration");
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const std::string prefix = "config fuzz.json: ";
  const Outcome<AppConfig> r = parse_config(text, "fuzz.json");
  if (!r) {
    const std::string& e = r.error();
    CMS_FUZZ_CHECK(e.compare(0, prefix.size(), prefix) == 0, "a rejection names the file");
    CMS_FUZZ_CHECK(e.size() > prefix.size() + 4, "a rejection has a reason");
    CMS_FUZZ_CHECK(e.find('\n') == std::string::npos, "a rejection is one line");
    return 0;
  }
  const AppConfig& c = r.value();
  CMS_FUZZ_CHECK(static_cast<bool>(validate(c)), "an accepted configuration validates");
  const std::string dump = dump_config(c);
  const Outcome<AppConfig> back = parse_config(dump, "dump");
  CMS_FUZZ_CHECK(static_cast<bool>(back), back ? "" : back.error().c_str());
  CMS_FUZZ_CHECK(identical(c, back.value()), "parse(dump(c)) == c bit for bit");
  CMS_FUZZ_CHECK(dump_config(back.value()) == dump, "dump is a fixed point");
  const RobotModel& m = c.controller.robot;
  CMS_FUZZ_CHECK(std::isfinite(c.controller.ik.Ts_s) && c.controller.ik.Ts_s > 0.0, "Ts > 0");
  for (int i = 0; i < kJoints; ++i) {
    CMS_FUZZ_CHECK(std::isfinite(m.q_min_rad(i)) && std::isfinite(m.q_max_rad(i)) && m.q_min_rad(i) < m.q_max_rad(i),
                   "q_min < q_max, finite");
    CMS_FUZZ_CHECK(std::isfinite(m.qd_max_rad_s(i)) && m.qd_max_rad_s(i) > 0.0, "qd_max > 0, finite");
    CMS_FUZZ_CHECK(std::isfinite(m.qdd_max_rad_s2(i)) && m.qdd_max_rad_s2(i) > 0.0, "qdd_max > 0, finite");
  }
  check_ik(c.controller);
  return 0;
}
