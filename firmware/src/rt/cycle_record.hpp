// One control cycle as the real-time loop hands it to the log writer: a plain
// fixed-size record (no Eigen, no pointers), copied through the SPSC ring.
#pragma once

#include "app_config.hpp"
#include "rt/cycle_reference.hpp"

#include "cms/core/ik_step.hpp"
#include "cms/core/spsc_ring.hpp"
#include "cms/hal/drive.hpp"

#include <array>
#include <cstddef>
#include <cstdint>
#include <type_traits>

namespace cms::app {

using Joints = std::array<double, core::kJoints>;

enum class LoopPhase : std::uint8_t {
  Running = 0,   //!< following the reference
  Stopping = 1,  //!< safe stop by the IK: reference frozen, rd_dot = 0, until every |u| < stop speed
  Braking = 2,   //!< the IK's stop did not settle in time: every joint decelerates at qdd_max
};

struct CycleRecord {
  std::uint64_t cycle = 0;  //!< nominal index k of this cycle (skipped indices have no record)
  double t_s = 0.0;         //!< k Ts
  Joints q_meas_rad{};      //!< NaN where the drive had no measurement
  Joints u_prev_rad_s{};
  Joints u_rad_s{};
  Joints target_rad{};      //!< target_{k+1} sent (the unchanged target if nothing was sent)
  Joints r_d{};
  Joints r{};
  double sigma_P = 0.0;
  double sigma_S = 0.0;
  double sigma_T = 0.0;
  double scale = 1.0;
  std::int64_t wake_latency_ns = 0;  //!< wake-up - deadline
  std::int64_t compute_ns = 0;       //!< wake-up -> target written
  std::uint32_t skipped_periods = 0; //!< periods skipped after this cycle (its work ran past the next deadline)
  core::Status status = core::kStatusOk;
  std::int32_t lock_passes = 0;
  core::JointMask locked = 0;
  core::JointMask meas_valid = 0;
  core::JointMask meas_predicted = 0;  //!< subset of meas_valid: the drive's prediction (CAN TPDO missing)
  // The drive's bus counters after this cycle (cumulative; 0 without a bus).
  std::uint32_t bus_tx_frames = 0;
  std::uint32_t bus_rx_frames = 0;
  std::uint32_t bus_dropped_frames = 0;
  std::uint32_t bus_error_frames = 0;
  core::ScaleCase scale_case = core::ScaleCase::Inside;
  hal::DriveFault drive_fault = hal::DriveFault::None;
  StreamState ref_state = StreamState::Streaming;
  LoopPhase phase = LoopPhase::Running;
  bool written = false;  //!< the drive accepted target_rad
};
static_assert(std::is_trivially_copyable_v<CycleRecord>);

//! The ring is sized at compile time (no heap inside it); the configured value
//! must match, so the setting documents the real capacity.
inline constexpr std::size_t kLogRingCapacity = LoopSettings{}.log_ring_capacity;
using LogRing = core::SpscRing<CycleRecord, kLogRingCapacity>;

inline Joints to_joints(const core::Vec6& v) noexcept {
  Joints a{};
  for (int i = 0; i < core::kJoints; ++i) a[static_cast<std::size_t>(i)] = v(i);
  return a;
}

inline core::Vec6 to_vec(const Joints& a) noexcept {
  core::Vec6 v;
  for (int i = 0; i < core::kJoints; ++i) v(i) = a[static_cast<std::size_t>(i)];
  return v;
}

}  // namespace cms::app
