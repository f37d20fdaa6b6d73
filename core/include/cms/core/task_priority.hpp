// Task-priority inversion, eq. (5), in a masked form that also serves eq. (10):
// columns of locked joints are removed (zeroed) and their rows of u are zero.
#pragma once

#include "cms/core/types.hpp"

namespace cms::core {

struct TaskPriorityResult {
  Vec6 u;          //!< joint velocities; exactly 0 on joints outside `free`
  double sigma_P = 0.0;  //!< smallest singular value of J_A
  double sigma_S = 0.0;  //!< smallest singular value of J_B (I - J_A° J_A)
};

//! eq. (5): u = J_A° w_A + (J_B (I - J_A° J_A))° (w_B - J_B J_A° w_A), with
//! A = {roll, pitch} (rows 3, 4), B = {R, alpha, z, yaw} (rows 0, 1, 2, 5) and
//! ° the damped pseudo-inverse of eqs. (6)-(7). Only joints in `free` move: with
//! a locked set L and w = w_d - J_L u_L this is the compensated law of eq. (10).
TaskPriorityResult task_priority(const Mat6& J, const Vec6& w, JointMask free, double eps,
                                 double lambda_max) noexcept;

}  // namespace cms::core
