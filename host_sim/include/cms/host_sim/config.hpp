// Configuration of the simulated robot controller: the six drives' plant, units,
// protection and the seeded, deterministic fault injection of cms-host-sim.
#pragma once

#include "cms/core/robot_model.hpp"
#include "cms/hal/canopen/can_drive.hpp"  // JointUnits
#include "cms/hal/canopen/protocol.hpp"
#include "cms/hal/sim_drive.hpp"          // SimDriveLimits

#include <array>
#include <cstddef>
#include <cstdint>

namespace cms::host_sim {

inline constexpr int kNodes = core::kJoints;  //!< one drive per joint
inline constexpr std::size_t kMaxEmcyInjections = 8;
inline constexpr std::size_t kMaxSdoAbortInjections = 8;
//! Longest TPDO delay the simulator holds frames for (its queue is fixed).
inline constexpr std::int64_t kMaxTpdoDelayNs = 1'000'000'000;

//! A node raises `code` at `at_s` seconds after the first SYNC and goes to Fault.
struct EmcyInjection {
  int joint = 0;  //!< 0-based
  double at_s = 0.0;
  std::uint16_t code = hal::canopen::kEmcyInjected;
};

//! A node answers every SDO write (download) to `index` with `code`.
struct SdoAbortInjection {
  int joint = 0;  //!< 0-based
  std::uint16_t index = 0;
  std::uint32_t code = hal::canopen::kSdoAbortNoObject;
};

//! Faults for tests. Joints are 0-based indices (node-ID = node_base + joint); times
//! are seconds after the first SYNC the simulator receives; < 0 means never.
struct FaultInjection {
  double drop_tpdo_fraction = 0.0;  //!< each TPDO1 is dropped with this probability
  std::uint64_t seed = 1;           //!< of the drop decisions (same seed, same drops)
  //! > 0: a drop that would make more than this many TPDO1 of one node missing in a
  //! row is skipped (the frame is sent). 0: no limit, drops are independent. Why:
  //! independent loss trips the protocol's "3 missing TPDO1 in a row" bus fault.
  std::uint32_t max_drop_burst = 0;
  //! From then on that node sends no TPDO1 (everything else goes on); < 0: never.
  std::array<double, kNodes> stop_tpdo_at_s{-1.0, -1.0, -1.0, -1.0, -1.0, -1.0};
  std::int64_t delay_tpdo_ns = 0;   //!< every TPDO1 goes out this long after its SYNC
  double delay_tpdo_at_s = 0.0;     //!< ... from this time on (0: from the first SYNC)
  std::array<double, kNodes> no_heartbeat_at_s{-1.0, -1.0, -1.0, -1.0, -1.0, -1.0};
  std::array<EmcyInjection, kMaxEmcyInjections> emcy{};
  std::size_t n_emcy = 0;
  double silent_at_s = -1.0;     //!< from then on no node sends anything
  core::JointMask never_boot = 0;  //!< bit i: node of joint i is dead (no frame, no answer)
  std::array<SdoAbortInjection, kMaxSdoAbortInjections> sdo_abort{};
  std::size_t n_sdo_abort = 0;
  //! A target beyond a limit faults the drive (EMCY + Fault). Off: the drive
  //! follows it anyway and only counts and logs the violation.
  bool fault_on_limit = true;
  //! Seconds after POWER-ON (not the first SYNC: start-up faults come before any SYNC) from
  //! which that node sends no frame at all; 0: not even its boot-up. Unlike never_boot the
  //! node still runs (NMT, CiA 402, plant), it is only never heard; < 0: never.
  std::array<double, kNodes> silent_node_at_s{-1.0, -1.0, -1.0, -1.0, -1.0, -1.0};
  //! At that time the node goes to Fault WITHOUT an EMCY: only its TPDO1 statusword (0x0008)
  //! tells the master; < 0: never.
  std::array<double, kNodes> fault_statusword_at_s{-1.0, -1.0, -1.0, -1.0, -1.0, -1.0};
  //! Each TPDO1 sent is sent twice, back to back, with this probability.
  double duplicate_tpdo_fraction = 0.0;
  //! Following fault: from then on that joint's plant follows its delayed target only through
  //! a first-order lag of time constant lag_time_constant_s (0: it sticks where it is), as a
  //! drive that no longer keeps up; its TPDO1 report where it really is. < 0: never.
  std::array<double, kNodes> lag_at_s{-1.0, -1.0, -1.0, -1.0, -1.0, -1.0};
  std::array<double, kNodes> lag_time_constant_s{};
  //! With this probability per SYNC the six TPDO1 go out in reverse node order, and per node
  //! and SYNC its TPDO1 is held back to go out after the NEXT SYNC, just before that SYNC's
  //! TPDO1 of the node and after those of the nodes sent before it (never two SYNCs in a row
  //! for one node, so each held frame is followed by a fresh one).
  double reorder_tpdo_fraction = 0.0;
};

struct SimRobotConfig {
  std::uint8_t node_base = 1;  //!< joint i is node node_base + i
  double Ts_s = 0.012;         //!< plant period; also the default interpolation period 0x60C2
  double delay_s = 0.04;       //!< structural delay of the plant (SimDrive)
  core::Vec6 q_start_rad = core::Vec6::Zero();
  hal::SimDriveLimits limits{};  //!< the drives' protection limits (the robot's own)
  //! A step is refused beyond Ts qd_max (1 + margin) (protocol: "a small configurable margin").
  double velocity_margin = 0.05;
  std::array<hal::canopen::JointUnits, kNodes> units{};
  std::uint16_t heartbeat_ms = 100;  //!< 0x1017 after power-on and reset (protocol: 100 ms)
  int sync_watchdog_periods = 3;     //!< protocol: no SYNC for 3 periods -> quick stop
  FaultInjection faults{};
};

//! The paper's robot: Ts, limits from `cfg`, start position `q_start_rad`,
//! delay 0.04 s, default units, no faults.
SimRobotConfig sim_robot_config(const core::ControllerConfig& cfg, const core::Vec6& q_start_rad) noexcept;

//! True if usable; otherwise why (NUL-terminated, naming the field and node) in why[0..n).
bool validate(const SimRobotConfig& cfg, char* why, std::size_t n) noexcept;

}  // namespace cms::host_sim
