// SimDrive seen through the CAN drive's wire: targets rounded to whole counts as CanDrive
// sends them, and optionally joints reported at their last target where a CAN run predicted.
#pragma once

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
      : sim_(c), counts_per_rad_(counts_per_rad), predicted_(predicted) {}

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
      wire(i) = static_cast<double>(std::llround(t(i) * counts_per_rad_)) / counts_per_rad_;
    }
    return sim_.write(wire);
  }
  bool faulted() const noexcept override { return sim_.faulted(); }
  const hal::DriveFaultInfo& fault() const noexcept override { return sim_.fault(); }
  void disable() noexcept override { sim_.disable(); }
  hal::DriveStats stats() const noexcept override { return sim_.stats(); }

 private:
  hal::SimDrive sim_;
  double counts_per_rad_;  //!< 0: targets go to the plant unrounded
  const std::vector<core::JointMask>* predicted_;
  std::size_t reads_ = 0;
  bool have_target_ = false;
  core::Vec6 target_ = core::Vec6::Zero();
};

}  // namespace cms::test
