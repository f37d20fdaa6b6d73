// SimDrive: an in-process Drive that behaves like the robot of paper Sec. II
// (delayed, interpolated execution of targets, drive-side protection, fault injection).
#pragma once

#include "cms/core/robot_model.hpp"
#include "cms/hal/drive.hpp"

#include <array>
#include <cstddef>
#include <cstdint>

namespace cms::hal {

//! Target history kept for the delay line, in cycles. Fixed so the drive never
//! allocates; a delay of up to kSimMaxDelayCycles periods fits (the measurement
//! interpolates between two stored targets, and the newest is needed too).
inline constexpr std::size_t kSimTargetHistory = 128;
inline constexpr std::size_t kSimMaxDelayCycles = kSimTargetHistory - 2;

//! The drive-side limits it protects (the robot's own, not the IK's margins).
struct SimDriveLimits {
  core::Vec6 q_min_rad;
  core::Vec6 q_max_rad;
  core::Vec6 qd_max_rad_s;
};

struct SimDriveConfig {
  double Ts_s = 0.0;             //!< control period (take it from IkParams)
  double delay_s = 0.04;         //!< structural delay target -> executed motion
  double quantum_rad = 0.0;      //!< encoder resolution of the measurement; 0 = exact
  core::Vec6 q_start_rad = core::Vec6::Zero();  //!< arm position at enable()
  std::int64_t fault_at_cycle = -1;             //!< inject a fault at this cycle; < 0 = never
  std::int64_t missing_from_cycle = -1;         //!< first cycle of lost measurements; < 0 = none
  std::int64_t missing_count = 0;               //!< how many cycles are lost
  core::JointMask missing_mask = core::kAllJoints;  //!< which joints are lost then
  //! Slack on the position and step checks, so a target the IK put exactly on a
  //! limit is not refused for one ulp of rounding.
  double protection_tolerance_rad = 1e-9;
  SimDriveLimits limits{};
};

//! Limits of the model (q range and qd_max) as the drive's protection limits.
SimDriveLimits sim_drive_limits(const core::RobotModel& robot) noexcept;

//! Config with the loop's Ts and the robot's limits, default delay and no faults.
SimDriveConfig sim_drive_config(const core::ControllerConfig& cfg,
                                const core::Vec6& q_start_rad) noexcept;

//! Plant model: the commanded targets, joined by straight lines (the robot's own
//! controller interpolates each increment at constant velocity over the cycle),
//! form p(t) with p(t_j) = target_j and p(t) = q_start for t <= 0. The measurement
//! of cycle k is p(t_k - delay), optionally rounded to the nearest quantum. With
//! delay 0 it is target_k itself, untouched by arithmetic.
class SimDrive final : public Drive {
 public:
  //! A config that validate() rejects leaves the drive faulted (InvalidConfig,
  //! reason from validate), so a misconfigured rig cannot move.
  explicit SimDrive(const SimDriveConfig& config) noexcept;

  //! True if `config` is usable; otherwise writes why (NUL-terminated) to why[0..n).
  static bool validate(const SimDriveConfig& config, char* why, std::size_t n) noexcept;

  IoResult enable() noexcept override;
  IoResult read(JointMeasurement& out) noexcept override;
  IoResult write(const core::Vec6& target_q_rad) noexcept override;
  bool faulted() const noexcept override { return state_ == State::Faulted; }
  const DriveFaultInfo& fault() const noexcept override { return fault_; }
  void disable() noexcept override;
  DriveStats stats() const noexcept override { return stats_; }

  //! Where the arm actually is now, p(t_k - delay), before quantisation
  //! (test and log access; the loop only sees read()).
  core::Vec6 plant_position_rad() const noexcept;
  //! The current cycle k.
  std::uint64_t cycle() const noexcept { return cycle_; }

 private:
  enum class State : std::uint8_t { Off, Enabled, Disabled, Faulted };

  const core::Vec6& target(std::uint64_t j) const noexcept;
  core::Vec6 plant_at(std::uint64_t k) const noexcept;
  core::Vec6 quantised(const core::Vec6& q) const noexcept;
  bool in_missing_window(std::uint64_t k) const noexcept;
  bool check_injected() noexcept;
  bool check_target(const core::Vec6& target_q_rad) noexcept;
  void latch(DriveFault code, int joint) noexcept;
  void hold_here() noexcept;

  SimDriveConfig cfg_;
  std::uint64_t delay_whole_ = 0;  //!< floor(delay / Ts)
  double delay_frac_ = 0.0;        //!< delay / Ts - floor, in [0, 1); 0 = on a sample
  State state_ = State::Off;
  std::uint64_t cycle_ = 0;
  std::array<core::Vec6, kSimTargetHistory> targets_{};  //!< target_j at j % capacity
  core::Vec6 held_rad_ = core::Vec6::Zero();  //!< frozen plant while disabled or faulted
  DriveFaultInfo fault_{};
  DriveStats stats_{};
};

}  // namespace cms::hal
