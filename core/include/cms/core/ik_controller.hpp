// The controller object: one update() per cycle, measurement and reference in, the next
// position target out. It owns the target history, the Smith predictor and the stop modes.
#pragma once

#include "cms/core/delay_line.hpp"
#include "cms/core/ik_step.hpp"
#include "cms/core/joint_move.hpp"

#include <array>
#include <cstddef>
#include <cstdint>

namespace cms::core {

//! How the command is made. The values are the log's stop_phase column.
enum class ControlPhase : std::uint8_t {
  Running = 0,   //!< following the reference
  Stopping = 1,  //!< safe stop by the IK: reference frozen at the last r_d used, rd_dot = 0
  Braking = 2,   //!< every joint decelerates at qdd_max (the IK still runs, for its diagnostics)
  Moving = 3,    //!< a joint-space move (JointMove): the targets are the profile's samples
};

//! How long the IK's own stop may take before the joint brake takes over. A settling
//! IK stop needs the longest braking time qd_max/qdd_max (2.3 s for the paper's A4) plus
//! a few CLIK time constants 1/K; beyond that it is not settling.
inline constexpr double kIkStopBudget_s = 3.0;
//! A stop is complete after this many consecutive cycles with every |u| below the stop
//! speed: one such cycle may be a zero crossing of a command still swinging.
inline constexpr int kRestCycles = 5;

//! Target history of the predictor. The longest model delay it can replay is
//! kMaxPredictorDelayCycles periods (0.744 s at Ts = 12 ms, 18 times the robot's 0.04 s).
inline constexpr std::size_t kPredictorHistory = 64;
using PredictorHistory = TargetHistory<kPredictorHistory>;
inline constexpr std::size_t kMaxPredictorDelayCycles = PredictorHistory::kMaxDelayCycles;

struct ControllerInput {
  Vec6 q_meas_rad = Vec6::Zero();    //!< the drive's measurement of this cycle
  JointMask meas_valid = kAllJoints; //!< joints measured this cycle (others carry no data)
  //! Subset of meas_valid: values the drive predicted rather than measured (a CAN TPDO
  //! missing). They are not a measurement of the plant, so c keeps its previous value there.
  JointMask meas_predicted = 0;
  Vec6 r_d = Vec6::Zero();
  Vec6 rd_dot = Vec6::Zero();
  bool has_reference = false;
};

struct ControllerOutput {
  //! False only before the first full measurement: nothing may be sent (CSP needs a start).
  bool started = false;
  ControlPhase phase = ControlPhase::Running;  //!< the phase that made this cycle's command
  Vec6 u_rad_s = Vec6::Zero();      //!< command over [t_k, t_k+1)
  Vec6 u_prev_rad_s = Vec6::Zero(); //!< the command before it
  Vec6 target_rad = Vec6::Zero();   //!< target_{k+1} = target_k + Ts u_k, to be sent now
  Vec6 q_hat_rad = Vec6::Zero();    //!< the state the IK ran on (NaN where unmeasured)
  Vec6 correction_rad = Vec6::Zero(); //!< c_k = q_meas - p^(t_k - d^), before its filter and bound
  double ferr_max_rad = 0.0;        //!< max |c_k,i|: the drive's following error
  int ferr_joint = 0;               //!< 1-based joint of ferr_max_rad (0: none)
  //! Set in the cycle the following-error window ran out: from it on the controller brakes.
  bool following_fault = false;
  bool at_rest = false;             //!< a stop phase has held every |u| < stop speed kRestCycles cycles
  //! Set in the cycle a move is complete: its last target sent, and held for the model's delay
  //! and kRestCycles more, so the arm itself is at the goal and at rest. The phase is then
  //! Running again (the caller follows, moves on, or ends).
  bool move_done = false;
  IkDiagnostics diag;
};

//! The cycle's state machine (ruckig-style update(input, output)), allocation-free and
//! bounded: one ik_step, one replay of the history, a few vector operations.
//!
//! Smith predictor (the paper's future work, Sec. VI): the drive executes target_j a delay
//! d after it was sent, q_meas,k = p(t_k - d). The controller replays its own targets
//! through the same delay model (TargetHistory::delayed, as SimDrive executes them) and
//! runs the IK on q^_k = target_k + c_k, c_k = q_meas,k - p^(t_k - d^). With a perfect
//! model c_k = 0 and the loop is the undelayed one of model (1); c_k carries what the model
//! does not know (mismatch, following error, quantisation). The position caps of (8)-(9)
//! run on target_k, where the arm will be, so the limits hold for the executed motion.
class IkController {
 public:
  //! stop_speed_rad_s: the speed below which a stop counts as at rest.
  IkController(const ControllerConfig& cfg, double stop_speed_rad_s) noexcept;

  //! One cycle. The first call with every joint measured takes the measurement as
  //! target_0 (CSP bring-up); before that the output has started = false.
  ControllerOutput update(const ControllerInput& in) noexcept;

  //! Running -> Stopping (later calls keep the first stop).
  void request_stop() noexcept;
  //! Any phase -> Braking.
  void request_brake() noexcept;
  //! -> Moving: from the next update on, a time-synchronised, jerk-limited move from the
  //! current target to `to` (plan_joint_move with `speed` and the configured jerk bound).
  //! Before the first update the move starts from the first measurement. The caller checks
  //! `to` against the limits (with MoveParams::pose_margin_rad) before anything moves.
  void request_move(const Vec6& to, double speed) noexcept;
  //! The move being executed (duration 0 when none).
  const JointMove& move() const noexcept { return move_; }

  ControlPhase phase() const noexcept { return phase_; }
  bool started() const noexcept { return started_; }
  //! target_k: the last target handed out (the start position before the first cycle).
  const Vec6& target() const noexcept { return target_; }
  //! The joint (1-based) whose following error stopped the run; 0 if none did.
  int following_fault_joint() const noexcept { return ferr_fault_joint_; }
  bool predictor_on() const noexcept { return predictor_on_; }

 private:
  void start_at(const Vec6& q) noexcept;
  void update_correction(const ControllerInput& in, ControllerOutput& out) noexcept;
  void stop_bookkeeping(ControllerOutput& out) noexcept;
  void move_step(ControllerOutput& out) noexcept;

  // Largest alignment first (clang-analyzer's padding check): the vectors, then scalars.
  Vec6 target_ = Vec6::Zero();
  Vec6 u_prev_ = Vec6::Zero();
  Vec6 c_ = Vec6::Zero();
  Vec6 c_filtered_ = Vec6::Zero();  //!< c through the low-pass: what q^ uses
  Vec6 frozen_r_d_ = Vec6::Zero();  //!< the reference a stop holds
  IkState ik_{};
  Vec6 move_to_ = Vec6::Zero();
  JointMove move_{};
  ControllerConfig cfg_;
  PredictorHistory history_{};
  double stop_speed_rad_s_ = 0.0;
  double c_gain_ = 1.0;  //!< 1 - exp(-Ts / predictor_filter_s); 1 = no filter
  double move_speed_ = 0.0;
  std::uint64_t ik_stop_limit_cycles_ = 0;
  std::uint64_t k_ = 0;  //!< targets handed out since the start: target_k is history_.at(k_)
  std::uint64_t stop_cycles_ = 0;
  std::uint64_t move_cycle_ = 0;   //!< cycles since the move started
  std::uint64_t move_hold_ = 0;    //!< cycles the goal must be held: the model's delay + kRestCycles
  DelaySplit model_{};
  int ferr_limit_cycles_ = 0;
  int ferr_fault_joint_ = 0;
  int rest_streak_ = 0;
  std::array<int, kJoints> ferr_cycles_{};  //!< consecutive cycles beyond the window, per joint
  bool predictor_on_ = false;
  bool started_ = false;
  ControlPhase phase_ = ControlPhase::Running;
  bool have_frozen_ = false;
  bool move_pending_ = false;  //!< request_move() seen, planned at the next update
};

}  // namespace cms::core
