// Last-moment joint-limit stop, eqs. (8)-(9), in the chatter-free discrete form
// of docs/IK.md: a speed cap that shrinks to 0 at the limit.
#pragma once

#include "cms/core/velocity_box.hpp"

namespace cms::core {

//! Admissible speed toward a limit at remaining distance e (margin already
//! subtracted): 0 for e <= 0; k e for e <= e_l; sqrt(2 alpha a e) - alpha a/(2k)
//! beyond, with k = 1/(2 Ts) and e_l = alpha a / (2 k^2). The square-root branch
//! is the switching curve (8) shifted by one cycle, so braking at alpha*a (eq. 9)
//! from the cap always remains possible; the linear branch halves the remaining
//! distance every cycle, so the limit is approached but never crossed.
double stop_speed_cap(double e, double a, double Ts, double alpha) noexcept;

//! Per-joint caps [-v_cap(q - q_min - delta), +v_cap(q_max - delta - q)]:
//! lo <= 0 <= hi always; outside the range the outward side is 0.
JointBox position_caps(const RobotModel& m, const IkParams& p, const Vec6& q) noexcept;

}  // namespace cms::core
