// Names of the IK status bits, for logs, summaries and people.
#include "cms/core/status.hpp"

namespace cms::core {

const char* status_bit_name(Status bit) noexcept {
  switch (bit) {
    case kStatusOk: return "ok";
    case kRefRejected: return "ref_rejected";
    case kMeasRejected: return "meas_rejected";
    case kRadialSingular: return "radial_singular";
    case kPitchSingular: return "pitch_singular";
    case kJointLocked: return "joint_locked";
    case kBrakeSaturated: return "brake_saturated";
    case kOutsideLimits: return "outside_limits";
    case kVelocityScaled: return "velocity_scaled";
    case kNoReference: return "no_reference";
    case kPrevCommandInvalid: return "prev_command_invalid";
    default: return "unknown";
  }
}

}  // namespace cms::core
