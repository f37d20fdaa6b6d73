// Speed caps of the last-moment stop (eqs. 8-9, chatter-free discrete form).
// Argument for the properties: see joint_limit.hpp and docs/IK.md.
#include "cms/core/joint_limit.hpp"

#include <cmath>

namespace cms::core {

double stop_speed_cap(double e, double a, double Ts, double alpha) noexcept {
  if (!(e > 0.0)) return 0.0;
  const double k = 1.0 / (2.0 * Ts);
  const double aa = alpha * a;
  const double e_l = aa / (2.0 * k * k);
  if (e <= e_l) return k * e;
  return std::sqrt(2.0 * aa * e) - aa / (2.0 * k);
}

JointBox position_caps(const RobotModel& m, const IkParams& p, const Vec6& q) noexcept {
  JointBox caps;
  for (int i = 0; i < kJoints; ++i) {
    const double a = m.qdd_max_rad_s2(i);
    const double up = m.q_max_rad(i) - p.stop_margin_rad - q(i);
    const double down = q(i) - m.q_min_rad(i) - p.stop_margin_rad;
    caps.hi(i) = stop_speed_cap(up, a, p.Ts_s, p.stop_alpha);
    caps.lo(i) = -stop_speed_cap(down, a, p.Ts_s, p.stop_alpha);
  }
  return caps;
}

}  // namespace cms::core
