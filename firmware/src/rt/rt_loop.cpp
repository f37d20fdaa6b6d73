// The real-time loop's cycle and its bookkeeping. No I/O, no allocation, no
// locks: the cycle's only outputs are the drive's target and one ring record.
#include "rt/rt_loop.hpp"

#include "cms/core/velocity_box.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace cms::app {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kNsPerSecond = 1e9;

std::uint32_t low32(std::uint64_t v) noexcept { return static_cast<std::uint32_t>(v); }

//! The bus counters as the log carries them (32-bit, wrapping after 4e9 frames: weeks).
void record_bus(const hal::DriveStats& s, CycleRecord& rec) noexcept {
  rec.bus_tx_frames = low32(s.bus_frames_sent);
  rec.bus_rx_frames = low32(s.bus_frames_received);
  rec.bus_dropped_frames = low32(s.bus_frames_dropped);
  rec.bus_error_frames = low32(s.bus_error_frames);
}

}  // namespace

const char* to_string(ExitReason r) noexcept {
  switch (r) {
    case ExitReason::Completed: return "completed";
    case ExitReason::Signal: return "signal";
    case ExitReason::Overruns: return "overruns";
    case ExitReason::StreamTimeout: return "stream_timeout";
    case ExitReason::StartTimeout: return "start_timeout";
    case ExitReason::DriveFault: return "drive_fault";
    case ExitReason::NoStartPosition: return "no_start_position";
  }
  return "unknown";
}

RtLoop::RtLoop(const LoopWiring& w) noexcept : w_(w) {
  const double Ts = w_.controller->ik.Ts_s;
  // Whole nanoseconds: deadline_k = deadline_0 + k period exactly, no drift.
  period_ns_ = std::llround(Ts * kNsPerSecond);
  stop_cycle_limit_ = static_cast<std::uint64_t>(std::max(1.0, std::ceil(w_.settings.stop_timeout_s / Ts)));
  ik_stop_cycle_limit_ = static_cast<std::uint64_t>(std::max(1.0, std::ceil(kIkStopBudget_s / Ts)));
}

bool RtLoop::start() noexcept {
  if (w_.drive->enable() != hal::IoResult::Ok) {
    end_run(ExitReason::DriveFault);
    return false;
  }
  deadline_ns_ = w_.clock->now_ns();
  return true;
}

LoopOutcome RtLoop::run() noexcept {
  if (start()) {
    while (step()) {
    }
  }
  return finish();
}

void RtLoop::begin_stop(ExitReason why) noexcept {
  if (phase_ != LoopPhase::Running) return;  // the first reason to stop is the one reported
  phase_ = LoopPhase::Stopping;
  out_.reason = why;
}

void RtLoop::end_run(ExitReason why) noexcept {
  out_.reason = why;
  done_ = true;
}

bool RtLoop::step() noexcept {
  if (done_) return false;
  w_.clock->sleep_until_ns(deadline_ns_);
  const std::int64_t wake = w_.clock->now_ns();

  if (phase_ == LoopPhase::Running) {
    const int sig = w_.stop_signal != nullptr ? w_.stop_signal->load(std::memory_order_relaxed) : 0;
    if (sig != 0) {
      out_.signal = sig;
      begin_stop(ExitReason::Signal);
    } else if (w_.run_cycles != 0 && k_ >= w_.run_cycles) {
      begin_stop(ExitReason::Completed);
    }
  }

  CycleRecord rec;
  rec.cycle = k_;
  rec.t_s = static_cast<double>(k_) * w_.controller->ik.Ts_s;
  rec.wake_latency_ns = wake - deadline_ns_;
  work(rec);
  const std::int64_t end = w_.clock->now_ns();
  rec.compute_ns = end - wake;

  ++out_.counters.cycles;
  out_.last_cycle = rec.cycle;
  if (rec.phase != LoopPhase::Running && rec.written) {
    ++out_.counters.stop_cycles;
    if (rec.phase == LoopPhase::Braking) ++out_.counters.brake_cycles;
    bool at_rest = true;
    for (std::size_t i = 0; i < rec.u_rad_s.size(); ++i) {
      at_rest = at_rest && std::fabs(rec.u_rad_s[i]) < w_.settings.stop_speed_rad_s;
    }
    rest_streak_ = at_rest ? rest_streak_ + 1 : 0;
    if (rest_streak_ >= kRestCycles) {
      out_.stopped_at_rest = true;
      done_ = true;
    } else if (out_.counters.stop_cycles >= stop_cycle_limit_) {
      out_.stop_timed_out = true;  // disable anyway: a stop that does not converge must still end
      done_ = true;
    } else if (phase_ == LoopPhase::Stopping && out_.counters.stop_cycles >= ik_stop_cycle_limit_) {
      phase_ = LoopPhase::Braking;
      out_.braked = true;
    }
  }
  if (!done_) advance_deadline(rec, end);
  push(rec);
  return !done_;
}

void RtLoop::work(CycleRecord& rec) noexcept {
  hal::Drive& drive = *w_.drive;
  const core::ControllerConfig& cfg = *w_.controller;
  rec.target_rad = to_joints(target_);

  hal::JointMeasurement m;
  if (drive.read(m) == hal::IoResult::Error) {
    rec.q_meas_rad.fill(kNaN);
    rec.drive_fault = drive.fault().code;
    rec.phase = phase_;
    end_run(ExitReason::DriveFault);
    return;
  }
  rec.meas_valid = m.valid;
  rec.meas_predicted = m.predicted;
  // An unmeasured joint is NaN whatever the backend left there, so the core's
  // measurement rejection applies: the cycle brakes toward rest within qdd_max
  // on its own estimate. Holding the old value instead would feed the CLIK a
  // position that is wrong by up to a period of motion (more with a plant delay).
  core::Vec6 q = m.q_rad;
  for (int i = 0; i < core::kJoints; ++i) {
    if (!core::has_joint(m.valid, i)) q(i) = kNaN;
  }
  rec.q_meas_rad = to_joints(q);
  if (m.valid != core::kAllJoints) ++out_.counters.meas_invalid_cycles;
  if (!have_target_) {
    // CSP: target_0 is where the arm is; without a full measurement there is
    // no target the loop could send without a jump.
    if (m.valid != core::kAllJoints) {
      rec.phase = phase_;
      end_run(ExitReason::NoStartPosition);
      return;
    }
    target_ = q;
    have_target_ = true;
    rec.target_rad = to_joints(target_);
  }

  RefSample ref;
  if (phase_ == LoopPhase::Running) {
    ref = w_.reference->next(rec.cycle, rec.t_s);
    const StreamState st = w_.reference->state();
    if (st == StreamState::TimedOut) begin_stop(ExitReason::StreamTimeout);
    if (st == StreamState::StartTimedOut) begin_stop(ExitReason::StartTimeout);
  }
  rec.ref_state = w_.reference->state();
  if (phase_ != LoopPhase::Running) {
    // Safe stop: the last reference used, at rest. The IK brings the joints
    // there within its limits; with none used yet it holds the current pose.
    ref.r_d = frozen_r_d_;
    ref.rd_dot.setZero();
    ref.valid = have_frozen_;
  }
  rec.phase = phase_;

  // The drive is commanded to target_ (with a plant delay the measurement lags
  // it): the position caps must hold for the targets.
  const core::IkInput in{q, u_prev_, ref.r_d, ref.rd_dot, ref.valid, true, target_};
  core::IkOutput o = core::ik_step(cfg, in, ik_state_);
  if (phase_ == LoopPhase::Braking) {
    // The IK still runs for the diagnostics of the pose; the command is the brake.
    const core::JointBox box = core::velocity_box(cfg.robot, cfg.ik.Ts_s, u_prev_);
    o.u_rad_s = core::Vec6::Zero().cwiseMax(box.lo).cwiseMin(box.hi);
  }
  const core::IkDiagnostics& d = o.diag;
  if (phase_ == LoopPhase::Running && (d.status & core::kMeasRejected) == 0U) {
    frozen_r_d_ = d.r_d;  // without a measurement d.r_d may be a never-set default
    have_frozen_ = true;
  }
  rec.u_prev_rad_s = to_joints(u_prev_);
  rec.u_rad_s = to_joints(o.u_rad_s);
  rec.r_d = to_joints(d.r_d);
  rec.r = to_joints(d.r);
  rec.sigma_P = d.sigma_P;
  rec.sigma_S = d.sigma_S;
  rec.sigma_T = d.sigma_T;
  rec.scale = d.scale;
  rec.scale_case = d.scale_case;
  rec.locked = d.locked;
  rec.lock_passes = d.lock_passes;
  rec.status = d.status;

  // target_{k+1} = target_k + Ts u_k: with no delay the drive reproduces the
  // integrator (1) exactly, and increments never accumulate in the drive.
  const core::Vec6 next = target_ + cfg.ik.Ts_s * o.u_rad_s;
  if (drive.write(next) != hal::IoResult::Ok) {
    rec.drive_fault = drive.fault().code;
    end_run(ExitReason::DriveFault);
    return;
  }
  rec.written = true;
  rec.target_rad = to_joints(next);
  target_ = next;
  u_prev_ = o.u_rad_s;
}

void RtLoop::advance_deadline(CycleRecord& rec, std::int64_t now_ns) noexcept {
  const std::int64_t next = deadline_ns_ + period_ns_;
  if (now_ns <= next) {
    deadline_ns_ = next;
    ++k_;
    consecutive_overruns_ = 0;
    return;
  }
  // Missed: skip to the first deadline still ahead, never run cycles back to back.
  const std::int64_t skipped = (now_ns - next) / period_ns_ + 1;
  rec.skipped_periods = static_cast<std::uint32_t>(std::min<std::int64_t>(skipped, UINT32_MAX));
  deadline_ns_ = next + skipped * period_ns_;
  k_ += 1 + static_cast<std::uint64_t>(skipped);
  LoopCounters& c = out_.counters;
  ++c.overruns;
  c.skipped_periods += static_cast<std::uint64_t>(skipped);
  ++consecutive_overruns_;
  c.max_consecutive_overruns = std::max(c.max_consecutive_overruns, consecutive_overruns_);
  if (consecutive_overruns_ >= static_cast<std::uint64_t>(std::max(1, w_.settings.max_consecutive_overruns))) {
    begin_stop(ExitReason::Overruns);
  }
}

void RtLoop::push(CycleRecord& rec) noexcept {
  record_bus(w_.drive->stats(), rec);
  if (!w_.ring->try_push(rec)) ++out_.counters.dropped_records;  // never block the cycle
}

LoopOutcome RtLoop::finish() noexcept {
  if (!out_.drive_disabled) {
    w_.drive->disable();
    out_.drive_disabled = true;
  }
  out_.fault = w_.drive->fault();
  out_.drive_stats = w_.drive->stats();
  out_.final_stream_state = w_.reference->state();
  return out_;
}

}  // namespace cms::app
