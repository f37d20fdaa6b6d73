// Names of the drive faults, for logs and the CLI (the log carries the code,
// people read the name).
#include "cms/hal/drive.hpp"

namespace cms::hal {

const char* to_string(DriveFault f) noexcept {
  switch (f) {
    case DriveFault::None: return "none";
    case DriveFault::TargetBeyondLimit: return "target_beyond_limit";
    case DriveFault::TargetTooFast: return "target_too_fast";
    case DriveFault::NonFiniteTarget: return "non_finite_target";
    case DriveFault::Injected: return "injected";
    case DriveFault::NotEnabled: return "not_enabled";
    case DriveFault::Communication: return "communication";
    case DriveFault::InvalidConfig: return "invalid_config";
    case DriveFault::StartupFailed: return "startup_failed";
    case DriveFault::DriveReported: return "drive_reported";
  }
  return "unknown";
}

}  // namespace cms::hal
