// The KR 500 as an Orocos KDL chain, built from RobotModel, and the check that KDL's Jacobian
// is our geometric Jacobian of the head point (so BM_Kdl_* solve the same problem).
#pragma once

#include "cms/core/robot_model.hpp"

namespace cms::bench {

struct KdlCheck {
  double max_jacobian_error = 0.0;  //!< max |J_kdl - J_ours| / max |J_ours| over the sets
  double max_position_error_m = 0.0;
  int configurations = 0;
  int skipped_pitch_singular = 0;  //!< not compared: J_CE uses the bounded E^-1 there
  bool ok() const { return max_jacobian_error <= 1e-12 && max_position_error_m <= 1e-12 && configurations > 0; }
};

KdlCheck kdl_self_check(const core::ControllerConfig& cfg);

}  // namespace cms::bench
