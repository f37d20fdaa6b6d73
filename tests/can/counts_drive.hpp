// SimDrive seen through the CAN drive's wire: targets rounded to whole counts as CanDrive
// sends them, and optionally joints reported at their last target where a CAN run predicted.
#pragma once

#include "cms/hal/canopen/can_drive.hpp"
#include "cms/hal/drive.hpp"
#include "cms/hal/sim_drive.hpp"

#include <cmath>
#include <cstddef>
#include <vector>

namespace cms::test {

//! The oracle of the CAN tests (can_replay, test_can_loop). Measurements are rounded by
//! SimDrive itself (set quantum_rad = 1 / counts_per_rad); `predicted`, if given, is the
//! per-read mask of joints to report at their last written target (protocol, cycle step 2).
class CountsDrive final : public hal::Drive {
 public:
  CountsDrive(const hal::SimDriveConfig& c, double counts_per_rad,
              const std::vector<core::JointMask>* predicted = nullptr)
      : sim_(c), limits_(c.limits), counts_per_rad_(counts_per_rad), predicted_(predicted) {
    units_.counts_per_rad = counts_per_rad;
  }

  hal::IoResult enable() noexcept override { return sim_.enable(); }
  hal::IoResult read(hal::JointMeasurement& out) noexcept override {
    const hal::IoResult r = sim_.read(out);
    if (r != hal::IoResult::Ok || predicted_ == nullptr) return r;
    if (!have_target_) target_ = out.q_rad;
    const core::JointMask p = reads_ < predicted_->size() ? (*predicted_)[reads_] : 0;
    ++reads_;
    for (int i = 0; i < core::kJoints; ++i) {
      if (core::has_joint(p, i)) out.q_rad(i) = target_(i);
    }
    out.predicted = p;
    return r;
  }
  hal::IoResult write(const core::Vec6& t) noexcept override {
    have_target_ = true;
    target_ = t;
    if (counts_per_rad_ <= 0.0) return sim_.write(t);
    core::Vec6 wire;
    for (int i = 0; i < core::kJoints; ++i) {
      std::int32_t c = 0;  // CanDrive's own rounding: nearest, inward at a limit
      if (!hal::canopen::target_to_counts(units_, t(i), limits_.q_min_rad(i), limits_.q_max_rad(i), c)) {
        return sim_.write(t);  // beyond int32 counts: no robot position; the plant sees it as sent
      }
      wire(i) = hal::canopen::counts_to_rad(units_, c);
    }
    return sim_.write(wire);
  }
  bool faulted() const noexcept override { return sim_.faulted(); }
  const hal::DriveFaultInfo& fault() const noexcept override { return sim_.fault(); }
  void disable() noexcept override { sim_.disable(); }
  hal::DriveStats stats() const noexcept override { return sim_.stats(); }

 private:
  hal::SimDrive sim_;
  hal::SimDriveLimits limits_;
  hal::canopen::JointUnits units_{};
  double counts_per_rad_;  //!< 0: targets go to the plant unrounded
  const std::vector<core::JointMask>* predicted_;
  std::size_t reads_ = 0;
  bool have_target_ = false;
  core::Vec6 target_ = core::Vec6::Zero();
};

}  // namespace cms::test
