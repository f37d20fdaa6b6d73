// The controller's cycle: predictor (delay-line replay of its own targets), following-error
// supervision, the IK step, the stop phases, and the next target; no heap, bounded work.
#include "cms/core/ik_controller.hpp"

#include "cms/core/velocity_box.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace cms::core {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

bool measured(const ControllerInput& in, int i) noexcept {
  return has_joint(in.meas_valid, i) && std::isfinite(in.q_meas_rad(i));
}

}  // namespace

// A delay the history cannot hold is refused by the configuration's validation; here it
// leaves the predictor off rather than replaying a wrong delay.
IkController::IkController(const ControllerConfig& cfg, double stop_speed_rad_s) noexcept
    : cfg_(cfg),
      stop_speed_rad_s_(stop_speed_rad_s),
      model_(split_delay(cfg.ik.predictor_delay_s, cfg.ik.Ts_s, kMaxPredictorDelayCycles)),
      predictor_on_(model_.fits && model_.cycles > 0.0) {
  const IkParams& p = cfg_.ik;
  const double Ts = p.Ts_s > 0.0 ? p.Ts_s : 1.0;
  ferr_limit_cycles_ = static_cast<int>(std::max(1.0, std::ceil(p.following_error_time_s / Ts - kDelaySnapCycles)));
  if (p.predictor_filter_s > 0.0) c_gain_ = 1.0 - std::exp(-Ts / p.predictor_filter_s);
  ik_stop_limit_cycles_ = static_cast<std::uint64_t>(std::max(1.0, std::ceil(kIkStopBudget_s / Ts)));
}

void IkController::start_at(const Vec6& q) noexcept {
  target_ = q;
  history_.fill(q);
  k_ = 0;
  started_ = true;
}

void IkController::request_stop() noexcept {
  if (phase_ == ControlPhase::Running) phase_ = ControlPhase::Stopping;
  // A move has no reference to freeze: it stops on the joint brake, which from any sample of
  // the profile ends before its goal (it decelerates at qdd_max >= the profile's F qdd_max).
  if (phase_ == ControlPhase::Moving) phase_ = ControlPhase::Braking;
  move_pending_ = false;
}

void IkController::request_move(const Vec6& to, double speed) noexcept {
  move_to_ = to;
  move_speed_ = speed;
  move_pending_ = true;
  phase_ = ControlPhase::Moving;
}

void IkController::move_step(ControllerOutput& out) noexcept {
  const double Ts = cfg_.ik.Ts_s;
  if (move_pending_) {
    move_ = plan_joint_move(cfg_.robot, target_, move_to_, move_speed_, cfg_.move.jerk_max_rad_s3);
    move_cycle_ = 0;
    move_hold_ = static_cast<std::uint64_t>(std::ceil(cfg_.ik.predictor_delay_s / Ts - kDelaySnapCycles)) + kRestCycles;
    move_pending_ = false;
  }
  ++move_cycle_;
  const double t = static_cast<double>(move_cycle_) * Ts;
  out.target_rad = move_.at(t);
  // The command is the sampled profile's difference quotient: its speed is a mean of the
  // profile's (<= F qd_max), its change a weighted mean of its acceleration (<= F qdd_max).
  out.u_rad_s = (out.target_rad - target_) / Ts;
  const double done_at = move_.duration() + static_cast<double>(move_hold_) * Ts;
  if (t >= done_at - 1e-9 * Ts) {
    out.move_done = true;
    phase_ = ControlPhase::Running;
  }
}

void IkController::request_brake() noexcept { phase_ = ControlPhase::Braking; }

void IkController::update_correction(const ControllerInput& in, ControllerOutput& out) noexcept {
  const IkParams& p = cfg_.ik;
  if (!predictor_on_) {
    // The IK runs on the measurement itself (the paper's loop), untouched by arithmetic.
    for (int i = 0; i < kJoints; ++i) out.q_hat_rad(i) = measured(in, i) ? in.q_meas_rad(i) : kNaN;
    return;
  }
  const Vec6 replay = history_.delayed(k_, model_);
  const double window = p.following_error_rad;
  for (int i = 0; i < kJoints; ++i) {
    const bool fresh = measured(in, i) && !has_joint(in.meas_predicted, i);
    if (fresh) {
      c_(i) = in.q_meas_rad(i) - replay(i);
      // Unfiltered it is c itself; filtered, exactly 0 stays 0 (a perfect model keeps
      // q^ = target_k bit for bit).
      c_filtered_(i) = c_gain_ == 1.0 ? c_(i) : c_filtered_(i) + c_gain_ * (c_(i) - c_filtered_(i));
    }
    out.correction_rad(i) = c_(i);
    const double mag = std::fabs(c_(i));
    if (mag > out.ferr_max_rad) {
      out.ferr_max_rad = mag;
      out.ferr_joint = i + 1;
    }
    // Following error: a joint beyond the window for the configured time is a drive that
    // does not follow. Only fresh measurements count; a held c neither starts nor ends it.
    if (fresh && window > 0.0) {
      auto& n = ferr_cycles_[static_cast<std::size_t>(i)];
      n = mag > window ? n + 1 : 0;
      if (n >= ferr_limit_cycles_ && ferr_fault_joint_ == 0) {
        ferr_fault_joint_ = i + 1;
        out.following_fault = true;
      }
    }
    // The bound keeps a wild measurement from steering the IK: beyond the window the run
    // stops anyway, and until then at most the window is believed.
    const double c_used = window > 0.0 ? std::clamp(c_filtered_(i), -window, window) : c_filtered_(i);
    out.q_hat_rad(i) = measured(in, i) ? target_(i) + c_used : kNaN;
  }
  if (out.following_fault) phase_ = ControlPhase::Braking;
}

void IkController::stop_bookkeeping(ControllerOutput& out) noexcept {
  if (out.phase == ControlPhase::Running || out.phase == ControlPhase::Moving) return;
  ++stop_cycles_;
  bool still = true;
  for (int i = 0; i < kJoints; ++i) still = still && std::fabs(out.u_rad_s(i)) < stop_speed_rad_s_;
  rest_streak_ = still ? rest_streak_ + 1 : 0;
  out.at_rest = rest_streak_ >= kRestCycles;
  // The IK's stop that has not settled within its budget hands over to the joint brake,
  // which from any command the IK produced ends inside the limits (the stop law's caps
  // leave room for braking at qdd_max).
  if (!out.at_rest && phase_ == ControlPhase::Stopping && stop_cycles_ >= ik_stop_limit_cycles_) {
    phase_ = ControlPhase::Braking;
  }
}

ControllerOutput IkController::update(const ControllerInput& in) noexcept {
  ControllerOutput out;
  const IkParams& p = cfg_.ik;
  if (!started_) {
    bool complete = in.meas_valid == kAllJoints;
    for (int i = 0; i < kJoints; ++i) complete = complete && measured(in, i);
    if (!complete) {
      out.phase = phase_;
      out.target_rad = target_;
      return out;
    }
    start_at(in.q_meas_rad);
  }
  out.started = true;
  update_correction(in, out);
  out.phase = phase_;

  IkInput ik_in;
  ik_in.q_meas_rad = out.q_hat_rad;
  ik_in.u_prev_rad_s = u_prev_;
  // The drive is commanded to target_k: the position caps hold for the targets, and with a
  // pure delay so for the executed motion.
  ik_in.has_commanded = true;
  ik_in.q_cmd_rad = target_;
  if (phase_ == ControlPhase::Running) {
    ik_in.r_d = in.r_d;
    ik_in.rd_dot = in.rd_dot;
    ik_in.has_reference = in.has_reference;
  } else if (phase_ == ControlPhase::Moving) {
    ik_in.has_reference = false;  // the IK runs for the diagnostics of the pose only
  } else {
    // Safe stop: the last reference used, at rest; with none used yet, hold the pose.
    ik_in.r_d = frozen_r_d_;
    ik_in.rd_dot = Vec6::Zero();
    ik_in.has_reference = have_frozen_;
  }
  const IkOutput o = ik_step(cfg_, ik_in, ik_);
  out.diag = o.diag;
  // A move has no task reference by design; "no reference yet" would misreport it.
  if (phase_ == ControlPhase::Moving) out.diag.status &= ~kNoReference;
  out.u_rad_s = o.u_rad_s;
  if (phase_ == ControlPhase::Braking) {
    const JointBox box = velocity_box(cfg_.robot, p.Ts_s, u_prev_);
    out.u_rad_s = Vec6::Zero().cwiseMax(box.lo).cwiseMin(box.hi);
  }
  if (phase_ == ControlPhase::Running && (o.diag.status & kMeasRejected) == 0U) {
    frozen_r_d_ = o.diag.r_d;  // without a measurement diag.r_d may be a never-set default
    have_frozen_ = true;
  }

  out.u_prev_rad_s = u_prev_;
  if (phase_ == ControlPhase::Moving) {
    move_step(out);
  } else {
    // target_{k+1} = target_k + Ts u_k: with no delay the drive reproduces the integrator
    // (1) exactly, and increments never accumulate in the drive.
    out.target_rad = target_ + p.Ts_s * out.u_rad_s;
  }
  target_ = out.target_rad;
  u_prev_ = out.u_rad_s;
  ++k_;
  history_.set(k_, target_);
  stop_bookkeeping(out);
  return out;
}

}  // namespace cms::core
