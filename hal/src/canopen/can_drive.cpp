// CanDrive, cyclic part (protocol, "One 12 ms cycle"): SYNC, TPDO1 collection with
// prediction, target checks, RPDO1, heartbeats, and the fault reaction (quick stop).
#include "cms/hal/canopen/can_drive.hpp"

#include "can_drive_text.hpp"
#include "cms/hal/canopen/cia402.hpp"

#include <array>
#include <cinttypes>
#include <cmath>
#include <cstdarg>
#include <limits>

namespace cms::hal::canopen {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
//! Attempts per frame when the TX queue is full; the rest waits for the next cycle.
constexpr int kSendAttempts = 3;
//! Frames handled before the SYNC at most: a flood of frames the filters let
//! through must not hold the cycle.
constexpr int kMaxDrain = 1024;
//! Relative slack on the step check, as SimDrive: Ts qd_max itself must pass.
constexpr double kStepRelSlack = 1e-9;

bool finite_interval(double lo, double hi) noexcept { return std::isfinite(lo) && std::isfinite(hi) && lo <= hi; }

bool validate(const CanDriveConfig& c, char* why, std::size_t n) noexcept {
  using detail::say;
  if (!(std::isfinite(c.Ts_s) && c.Ts_s > 0.0)) {
    say(why, n, "Ts_s %g s: must be finite and > 0", c.Ts_s);
    return false;
  }
  // Six drives after the base, and 127 stays the controller's (protocol, "Nodes").
  if (c.node_base < 1 || c.node_base + 5 >= kControllerNodeId) {
    say(why, n, "node_base %u: nodes base..base+5 must lie in 1..126", static_cast<unsigned>(c.node_base));
    return false;
  }
  if (!(std::isfinite(c.protection_tolerance_rad) && c.protection_tolerance_rad >= 0.0)) {
    say(why, n, "protection_tolerance_rad %g: must be finite and >= 0", c.protection_tolerance_rad);
    return false;
  }
  if (c.boot_timeout_ns <= 0 || c.sdo_timeout_ns <= 0 || c.enable_timeout_ns <= 0 || c.collect_deadline_ns <= 0 ||
      c.heartbeat_timeout_ns <= 0) {
    say(why, n, "%s", "boot, SDO, enable, collect and heartbeat timeouts must be > 0");
    return false;
  }
  if (c.heartbeat_period_ms == 0) {
    say(why, n, "%s", "heartbeat_period_ms 0: the protocol monitors heartbeats, so it must be > 0");
    return false;
  }
  if (c.max_missing_tpdo < 1) {
    say(why, n, "max_missing_tpdo %d: must be >= 1", c.max_missing_tpdo);
    return false;
  }
  for (int i = 0; i < core::kJoints; ++i) {
    const JointUnits& u = c.units[static_cast<std::size_t>(i)];
    if ((u.sign != 1 && u.sign != -1) || !(std::isfinite(u.counts_per_rad) && u.counts_per_rad > 0.0)) {
      say(why, n, "joint %d: units need sign +1 or -1 and counts_per_rad > 0 (have %d, %g)", i + 1, u.sign,
          u.counts_per_rad);
      return false;
    }
    if (!finite_interval(c.limits.q_min_rad(i), c.limits.q_max_rad(i))) {
      say(why, n, "joint %d: q range [%g, %g] rad is not a finite interval", i + 1, c.limits.q_min_rad(i),
          c.limits.q_max_rad(i));
      return false;
    }
    if (!(std::isfinite(c.limits.qd_max_rad_s(i)) && c.limits.qd_max_rad_s(i) > 0.0)) {
      say(why, n, "joint %d: qd_max %g rad/s must be finite and > 0", i + 1, c.limits.qd_max_rad_s(i));
      return false;
    }
  }
  return true;
}

void error_bits_text(char* buf, std::size_t n, std::uint32_t bits) noexcept {
  struct Name {
    std::uint32_t bit;
    const char* text;
  };
  static constexpr auto kNames = std::to_array<Name>({
      {kCanErrBusOff, "bus-off"},           {kCanErrController, "controller problem"},
      {kCanErrTxTimeout, "TX timeout"},     {kCanErrLostArbitration, "lost arbitration"},
      {kCanErrProtocol, "protocol violation"}, {kCanErrTransceiver, "transceiver"},
      {kCanErrNoAck, "no ACK"},             {kCanErrBusError, "bus error"},
      {kCanErrRestarted, "restarted"},
  });
  detail::Appender out(buf, n);
  const char* sep = "";
  for (const Name& nm : kNames) {
    if ((bits & nm.bit) != 0U) {
      out.add("%s%s", sep, nm.text);
      sep = ", ";
    }
  }
}

}  // namespace

std::size_t master_cob_ids(std::uint8_t node_base, std::uint32_t* out, std::size_t n) noexcept {
  static constexpr std::array<std::uint32_t, 4> kBases = {kCobEmcy, kCobTpdo1, kCobSdoTx, kCobHeartbeat};
  std::size_t w = 0;
  for (std::uint32_t i = 0; i < 6; ++i) {
    for (const std::uint32_t b : kBases) {
      if (w < n && out != nullptr) out[w++] = b + node_base + i;
    }
  }
  return w;
}

CanDrive::CanDrive(CanBus& bus, MonoClock& clock, const CanDriveConfig& cfg) noexcept
    : bus_(bus), clock_(clock), cfg_(cfg) {
  std::array<char, kFaultReasonSize> why{};
  if (!validate(cfg_, why.data(), why.size())) {
    config_ok_ = false;
    faulted_ = true;
    fault_.code = DriveFault::InvalidConfig;
    detail::say(fault_.reason.data(), fault_.reason.size(), "invalid config: %s", why.data());
  }
}

bool CanDrive::node_index(std::uint8_t node, std::size_t& i) const noexcept {
  if (node < cfg_.node_base || node >= cfg_.node_base + kNodes) return false;
  i = static_cast<std::size_t>(node - cfg_.node_base);
  return true;
}

double counts_to_rad(const JointUnits& u, std::int32_t counts) noexcept {
  return static_cast<double>(u.sign) * static_cast<double>(static_cast<std::int64_t>(counts) - u.zero_offset_counts) /
         u.counts_per_rad;
}

bool rad_to_counts(const JointUnits& u, double q, std::int32_t& counts) noexcept {
  const double c = std::round(static_cast<double>(u.zero_offset_counts) + static_cast<double>(u.sign) * q * u.counts_per_rad);
  if (!(c >= static_cast<double>(std::numeric_limits<std::int32_t>::min()) &&
        c <= static_cast<double>(std::numeric_limits<std::int32_t>::max()))) {
    return false;
  }
  counts = static_cast<std::int32_t>(c);
  return true;
}

bool target_to_counts(const JointUnits& u, double q, double lo, double hi, std::int32_t& counts) noexcept {
  if (!rad_to_counts(u, q, counts)) return false;
  // The nearest count may lie up to half a count beyond a limit the target is on (A2 at
  // -42 deg: -733038 counts is 0.29 urad beyond); the drive must never be sent that. A
  // target beyond the limit (within the tolerance check_target allows) is left as it is.
  if (!(q >= lo && q <= hi)) return true;
  const double back = counts_to_rad(u, counts);
  if (back >= lo && back <= hi) return true;
  // q grows with counts for sign +1 and shrinks for -1: inward from q_max is -sign counts.
  const std::int64_t inward = back > hi ? -u.sign : u.sign;
  const std::int64_t c = static_cast<std::int64_t>(counts) + inward;
  if (c < std::numeric_limits<std::int32_t>::min() || c > std::numeric_limits<std::int32_t>::max()) return true;
  const auto moved = static_cast<std::int32_t>(c);
  // A range narrower than a count may hold no count at all: then the nearest stays.
  const double moved_back = counts_to_rad(u, moved);
  if (moved_back >= lo && moved_back <= hi) counts = moved;
  return true;
}

double CanDrive::counts_to_rad(std::size_t i, std::int32_t counts) const noexcept {
  return canopen::counts_to_rad(cfg_.units[i], counts);
}

bool CanDrive::target_to_counts(std::size_t i, double q, std::int32_t& counts) const noexcept {
  const int j = static_cast<int>(i);
  return canopen::target_to_counts(cfg_.units[i], q, cfg_.limits.q_min_rad(j), cfg_.limits.q_max_rad(j), counts);
}

// NOLINTNEXTLINE(cert-dcl50-cpp): printf-style on purpose (format attribute in can_drive.hpp), see detail::say()
void CanDrive::latch(DriveFault code, std::uint8_t node, const char* fmt, ...) noexcept {
  if (faulted_) return;  // the first cause is the one reported
  faulted_ = true;
  fault_.code = code;
  std::size_t i = 0;
  fault_.joint = node_index(node, i) ? static_cast<int>(i) + 1 : 0;
  fault_node_ = node;
  va_list args;
  va_start(args, fmt);
  detail::vsay(fault_.reason.data(), fault_.reason.size(), fmt, args);
  va_end(args);
  if (nmt_started_) quick_stop();
}

void CanDrive::quick_stop() noexcept {
  // Protocol, "Fault": hold the last target, controlword quick stop, to every drive.
  for (std::size_t i = 0; i < kNodes; ++i) {
    NodeState& n = nodes_[i];
    n.pending = false;
    if (send(encode_rpdo1(node_id(i), kCwQuickStop, n.target_counts)) == IoResult::Ok) {
      n.cw_sent = kCwQuickStop;
      ++mstats_.rpdos_sent;
    }
  }
}

IoResult CanDrive::send(const CanFrame& f, int tried) noexcept {
  if (tried >= kSendAttempts) return IoResult::WouldBlock;
  if (tried > 0) ++mstats_.tx_retries;
  for (int attempt = tried + 1;; ++attempt) {
    const IoResult r = bus_.send(f);
    if (r != IoResult::WouldBlock || attempt >= kSendAttempts) return r;
    ++mstats_.tx_retries;
  }
}

bool CanDrive::send_or_fault(const CanFrame& f, const char* what) noexcept {
  const IoResult r = send(f);
  if (r == IoResult::Ok) return true;
  const DriveFault code = phase_ == Phase::Starting ? DriveFault::StartupFailed : DriveFault::Communication;
  latch(code, 0, "CAN send of %s failed (%s)", what,
        r == IoResult::WouldBlock ? "TX queue full" : "bus unusable");
  return false;
}

void CanDrive::heartbeat_if_due() noexcept {
  const std::int64_t now = clock_.now_ns();
  if (now < hb_due_ns_) return;
  const NmtState s = nmt_started_ ? NmtState::Operational : NmtState::PreOperational;
  if (send(encode_heartbeat(kControllerNodeId, s)) == IoResult::Ok) ++mstats_.heartbeats_sent;
  const std::int64_t period = static_cast<std::int64_t>(cfg_.heartbeat_period_ms) * 1'000'000;
  hb_due_ns_ += period;
  if (hb_due_ns_ <= now) hb_due_ns_ = now + period;  // fell behind: no burst of heartbeats
}

IoResult CanDrive::wait_frame(CanFrame& f, std::int64_t deadline_ns) noexcept {
  for (;;) {
    heartbeat_if_due();
    const std::int64_t until = hb_due_ns_ < deadline_ns ? hb_due_ns_ : deadline_ns;
    const IoResult r = bus_.receive(f, until);
    if (r != IoResult::WouldBlock) return r;
    if (clock_.now_ns() >= deadline_ns) return IoResult::WouldBlock;
  }
}

bool CanDrive::idle_until(std::int64_t deadline_ns, Ctx ctx) noexcept {
  for (;;) {
    CanFrame f;
    const IoResult r = wait_frame(f, deadline_ns);
    if (r == IoResult::WouldBlock) return !faulted_;
    if (r == IoResult::Error) {
      latch(ctx == Ctx::Stopping ? DriveFault::Communication : DriveFault::StartupFailed, 0,
            "%s", "CAN receive failed (bus unusable)");
      return false;
    }
    Rx rx;
    dispatch(f, ctx, rx);
    // Its SYNC's collection is over (the stop sequence only waits for its TPDOs).
    if (rx.kind == Rx::Kind::Tpdo && ctx != Ctx::Stopping) ++mstats_.tpdos_late;
    if (faulted_) return false;
  }
}

void CanDrive::on_error_frame(const CanFrame& f, Ctx ctx) noexcept {
  // Only bus-off ends the run; the others are the bus's counters (protocol, "Fault").
  if ((f.error & kCanErrBusOff) == 0U || ctx == Ctx::Stopping) return;
  std::array<char, 64> bits{};
  error_bits_text(bits.data(), bits.size(), f.error);
  if (ctx == Ctx::Cyclic) {
    latch(DriveFault::Communication, 0, "CAN bus-off (error frame: %s) at cycle %" PRIu64, bits.data(), cycle_);
  } else {
    latch(DriveFault::StartupFailed, 0, "CAN bus-off (error frame: %s) during start-up", bits.data());
  }
}

void CanDrive::dispatch(const CanFrame& f, Ctx ctx, Rx& rx) noexcept {
  rx.kind = Rx::Kind::None;
  if (is_error(f)) {
    on_error_frame(f, ctx);
    return;
  }
  if (f.id == kCobSync) {  // we are the only SYNC producer: our own, echoed by the bus
    rx.kind = Rx::Kind::SyncEcho;
    return;
  }
  const Classified c = classify(f.id);
  std::size_t i = 0;
  if (!node_index(c.node, i)) {
    ++mstats_.unexpected_frames;
    return;
  }
  NodeState& n = nodes_[i];
  const std::uint8_t node = c.node;
  switch (c.kind) {
    case FrameKind::Tpdo1:
      if (!decode_tpdo1(f, rx.pdo)) break;
      rx.kind = Rx::Kind::Tpdo;
      rx.idx = i;
      return;
    case FrameKind::SdoResponse:
      if (ctx != Ctx::Config || !decode_sdo_response(f, rx.sdo)) break;
      rx.kind = Rx::Kind::Sdo;
      rx.idx = i;
      return;
    case FrameKind::Emcy: {
      Emcy e;
      if (!decode_emcy(f, e)) break;
      ++mstats_.emcy_received;
      n.last_emcy = e.error_code;
      n.emcy_seen = e.error_code != kEmcyNoError;
      if (ctx == Ctx::Cyclic && e.error_code != kEmcyNoError) {
        latch(DriveFault::DriveReported, node, "node %u: EMCY 0x%04X (%s), register 0x%02X, at cycle %" PRIu64,
              static_cast<unsigned>(node), static_cast<unsigned>(e.error_code), emcy_text(e.error_code),
              static_cast<unsigned>(e.error_register), cycle_);
      }
      return;
    }
    case FrameKind::Heartbeat: {
      Heartbeat h;
      if (!decode_heartbeat(f, h)) break;
      ++mstats_.heartbeats_received;
      n.hb_seen = true;
      n.hb_state = h.state;
      n.hb_last_ns = clock_.now_ns();
      // Cyclic phase: a drive that is not operational processes no PDOs; boot-up
      // means it was reset behind our back (protocol, "Fault").
      if (ctx == Ctx::Cyclic && h.state != NmtState::Operational) {
        const char* s = h.state == NmtState::BootUp    ? "boot-up (the node was reset)"
                        : h.state == NmtState::Stopped ? "stopped"
                                                       : "pre-operational";
        latch(DriveFault::Communication, node, "node %u: heartbeat reports NMT state %s at cycle %" PRIu64,
              static_cast<unsigned>(node), s, cycle_);
      }
      return;
    }
    default:
      break;
  }
  ++mstats_.unexpected_frames;
}

bool CanDrive::check_heartbeats(Ctx ctx) noexcept {
  if (!hb_watch_) return true;
  const std::int64_t now = clock_.now_ns();
  for (std::size_t i = 0; i < kNodes; ++i) {
    const std::int64_t silent = now - nodes_[i].hb_last_ns;
    if (silent > cfg_.heartbeat_timeout_ns) {
      latch(ctx == Ctx::Cyclic ? DriveFault::Communication : DriveFault::StartupFailed, node_id(i),
            "node %u: heartbeat lost (none for %" PRId64 " ms, timeout %" PRId64 " ms)",
            static_cast<unsigned>(node_id(i)), silent / 1'000'000, cfg_.heartbeat_timeout_ns / 1'000'000);
      return false;
    }
  }
  return true;
}

IoResult CanDrive::read(JointMeasurement& out) noexcept {
  out.cycle = cycle_;
  if (!faulted_ && phase_ != Phase::Enabled) {
    latch(DriveFault::NotEnabled, 0, "read() %s", phase_ == Phase::Disabled ? "after disable()" : "before enable()");
  }
  const auto fail = [&]() noexcept {
    out.q_rad = core::Vec6::Constant(kNaN);
    out.valid = 0;
    out.predicted = 0;
    ++stats_.errors;
    return IoResult::Error;
  };
  if (faulted_) return fail();

  // Whatever is queued now predates this SYNC: TPDOs there missed their cycle.
  for (int k = 0; k < kMaxDrain; ++k) {
    CanFrame f;
    const IoResult r = bus_.receive(f, clock_.now_ns());
    if (r == IoResult::WouldBlock) break;
    if (r == IoResult::Error) {
      latch(DriveFault::Communication, 0, "CAN receive failed (bus unusable) at cycle %" PRIu64, cycle_);
      return fail();
    }
    Rx rx;
    dispatch(f, Ctx::Cyclic, rx);
    if (rx.kind == Rx::Kind::Tpdo) ++mstats_.tpdos_late;
    if (faulted_) return fail();
  }

  // RPDOs the TX queue refused last cycle still reach their SYNC.
  for (std::size_t i = 0; i < kNodes; ++i) {
    NodeState& n = nodes_[i];
    if (n.pending && send(n.pending_frame) == IoResult::Ok) {
      n.pending = false;
      ++mstats_.rpdos_sent;
    }
  }

  const std::int64_t t_sync = clock_.now_ns();
  const IoResult rs = send(encode_sync());
  if (rs == IoResult::Error) {
    latch(DriveFault::Communication, 0, "CAN send of SYNC failed (bus unusable) at cycle %" PRIu64, cycle_);
    return fail();
  }
  if (rs == IoResult::Ok) ++mstats_.syncs_sent;  // refused: the TPDOs stay missing, counted below
  last_sync_ns_ = t_sync;

  // Protocol, cycle step 2: collect the six TPDO1 until the collect deadline.
  const std::int64_t deadline = t_sync + cfg_.collect_deadline_ns;
  std::uint32_t got = 0;
  bool after_sync = !sync_echo_;
  // Once all six are in, what is already queued is still read (no waiting): a node's TPDO1 of
  // the previous SYNC, late past ours, may have completed the set with its fresh one right
  // behind it, and the later one is the measurement (below).
  for (int extra = 0; got != kAllNodes || extra < kMaxDrain; extra += got == kAllNodes ? 1 : 0) {
    CanFrame f;
    const IoResult r = bus_.receive(f, got == kAllNodes ? clock_.now_ns() : deadline);
    if (r == IoResult::WouldBlock) break;
    if (r == IoResult::Error) {
      latch(DriveFault::Communication, 0, "CAN receive failed (bus unusable) at cycle %" PRIu64, cycle_);
      return fail();
    }
    Rx rx;
    dispatch(f, Ctx::Cyclic, rx);
    if (faulted_) return fail();
    if (rx.kind == Rx::Kind::SyncEcho) {
      after_sync = true;
      continue;
    }
    if (rx.kind == Rx::Kind::Tpdo && !after_sync) {
      ++mstats_.tpdos_late;  // queued before our SYNC: sampled at the previous one
      continue;
    }
    if (rx.kind == Rx::Kind::Tpdo) {
      NodeState& n = nodes_[rx.idx];
      // A second one in the window: the first was the previous SYNC's, late.
      if ((got >> rx.idx) & 1U) ++mstats_.tpdos_late;
      else ++mstats_.tpdos_received;
      got |= 1U << rx.idx;
      n.statusword = rx.pdo.word;
      n.actual_counts = rx.pdo.position_counts;
      const Cia402State s = decode_statusword(rx.pdo.word);
      if (s != Cia402State::OperationEnabled) {
        latch(DriveFault::DriveReported, rx.pdo.node,
              "node %u: statusword 0x%04X reports %s (expected operation enabled) at cycle %" PRIu64,
              static_cast<unsigned>(rx.pdo.node), static_cast<unsigned>(rx.pdo.word), to_string(s), cycle_);
        return fail();
      }
    }
    // No deadline check here: receive() hands out what is already queued even past the
    // deadline and waits only while the queue is empty. A TPDO queued while this thread was
    // preempted (by the drives' own traffic, say) arrived in its cycle.
  }
  if (!check_heartbeats(Ctx::Cyclic)) return fail();

  out.valid = core::kAllJoints;
  out.predicted = 0;
  for (std::size_t i = 0; i < kNodes; ++i) {
    NodeState& n = nodes_[i];
    const int j = static_cast<int>(i);
    if ((got >> i) & 1U) {
      n.missing_run = 0;
      out.q_rad(j) = counts_to_rad(i, n.actual_counts);
      continue;
    }
    // Protocol, cycle step 2: predicted as the last commanded position.
    out.q_rad(j) = target_rad_(j);
    out.predicted = static_cast<core::JointMask>(out.predicted | (1U << i));
    ++mstats_.tpdo_missing[i];
    ++stats_.predicted_measurements;
    if (++n.missing_run >= cfg_.max_missing_tpdo) {
      latch(DriveFault::Communication, node_id(i), "node %u: TPDO1 missing in %d consecutive cycles (cycle %" PRIu64 ")",
            static_cast<unsigned>(node_id(i)), n.missing_run, cycle_);
    }
  }
  if (out.predicted != 0) ++stats_.missing_measurements;
  if (faulted_) return fail();
  ++stats_.reads;
  return IoResult::Ok;
}

bool CanDrive::check_target(const core::Vec6& t) noexcept {
  const double tol = cfg_.protection_tolerance_rad;
  const SimDriveLimits& L = cfg_.limits;
  for (std::size_t i = 0; i < kNodes; ++i) {
    const int j = static_cast<int>(i);
    if (!std::isfinite(t(j))) {
      latch(DriveFault::NonFiniteTarget, node_id(i), "joint %d: non-finite target %f at cycle %" PRIu64, j + 1, t(j),
            cycle_);
      return false;
    }
  }
  for (std::size_t i = 0; i < kNodes; ++i) {
    const int j = static_cast<int>(i);
    const bool above = t(j) > L.q_max_rad(j) + tol;
    const bool below = t(j) < L.q_min_rad(j) - tol;
    if (above || below) {
      const double limit = above ? L.q_max_rad(j) : L.q_min_rad(j);
      latch(DriveFault::TargetBeyondLimit, node_id(i),
            "joint %d: target %.2f deg beyond %s %.2f deg (by %.3g deg) at cycle %" PRIu64, j + 1,
            core::rad2deg(t(j)), above ? "q_max" : "q_min", core::rad2deg(limit),
            core::rad2deg(std::fabs(t(j) - limit)), cycle_);
      return false;
    }
  }
  for (std::size_t i = 0; i < kNodes; ++i) {
    const int j = static_cast<int>(i);
    const double step = std::fabs(t(j) - target_rad_(j));
    const double max_step = cfg_.Ts_s * L.qd_max_rad_s(j) * (1.0 + kStepRelSlack) + tol;
    if (step > max_step) {
      latch(DriveFault::TargetTooFast, node_id(i),
            "joint %d: step %.3f deg = %.2f deg/s beyond qd_max %.2f deg/s at cycle %" PRIu64, j + 1,
            core::rad2deg(step), core::rad2deg(step / cfg_.Ts_s), core::rad2deg(L.qd_max_rad_s(j)), cycle_);
      return false;
    }
  }
  for (std::size_t i = 0; i < kNodes; ++i) {
    std::int32_t c = 0;
    if (!target_to_counts(i, t(static_cast<int>(i)), c)) {
      latch(DriveFault::TargetBeyondLimit, node_id(i), "joint %d: target %.2f deg is outside the int32 counts range at cycle %" PRIu64,
            static_cast<int>(i) + 1, core::rad2deg(t(static_cast<int>(i))), cycle_);
      return false;
    }
  }
  return true;
}

IoResult CanDrive::write(const core::Vec6& target_q_rad) noexcept {
  if (!faulted_ && phase_ != Phase::Enabled) {
    latch(DriveFault::NotEnabled, 0, "write() %s", phase_ == Phase::Disabled ? "after disable()" : "before enable()");
  }
  if (!faulted_ && !check_target(target_q_rad)) ++stats_.protection_faults;  // nothing of it was sent
  if (faulted_) {
    ++stats_.errors;
    return IoResult::Error;
  }
  // The six RPDO1 in one batch (one system call on SocketCAN); a refused one is retried alone.
  std::array<CanFrame, kNodes> frames{};
  std::array<IoResult, kNodes> results{};
  for (std::size_t i = 0; i < kNodes; ++i) {
    std::int32_t c = 0;
    target_to_counts(i, target_q_rad(static_cast<int>(i)), c);  // in range: check_target
    nodes_[i].target_counts = c;
    frames[i] = encode_rpdo1(node_id(i), kCwEnableOperation, c);
  }
  const std::size_t refused_at = bus_.send_batch(frames.data(), results.data(), kNodes);
  for (std::size_t i = 0; i < kNodes; ++i) {
    NodeState& n = nodes_[i];
    const CanFrame& f = frames[i];
    IoResult r = results[i];
    // The batch stops at the first refused frame: it was tried once, the rest not yet.
    if (r == IoResult::WouldBlock) r = send(f, i == refused_at ? 1 : 0);
    if (r == IoResult::Error) {
      latch(DriveFault::Communication, node_id(i), "CAN send of RPDO1 to node %u failed (bus unusable) at cycle %" PRIu64,
            static_cast<unsigned>(node_id(i)), cycle_);
      ++stats_.errors;
      return IoResult::Error;
    }
    // Refused: kept and resent before the next SYNC, unless a newer target replaces it.
    n.pending = r == IoResult::WouldBlock;
    if (n.pending) n.pending_frame = f;
    else ++mstats_.rpdos_sent;
    n.cw_sent = kCwEnableOperation;
  }
  target_rad_ = target_q_rad;
  ++cycle_;
  ++stats_.writes;
  heartbeat_if_due();
  return IoResult::Ok;
}

void CanDrive::disable() noexcept {
  bus_.refresh_stats();  // the kernel's drop count, for the summary
  if (!sent_anything_) return;
  if (faulted_ || phase_ != Phase::Enabled) {
    // After a fault the quick stop is held; no SYNC latches anything new.
    if (phase_ != Phase::Disabled && send(encode_nmt(NmtCommand::Stop, 0)) == IoResult::Ok) {
      nmt_started_ = false;
    }
    phase_ = Phase::Disabled;
    return;
  }
  // Protocol, "Normal stop": disable operation, shutdown, each latched by a SYNC
  // at the cycle's period, then NMT stop.
  for (const std::uint16_t cw : {kCwSwitchOn, kCwShutdown}) {
    for (std::size_t i = 0; i < kNodes; ++i) {
      NodeState& n = nodes_[i];
      n.pending = false;
      if (send(encode_rpdo1(node_id(i), cw, n.target_counts)) == IoResult::Ok) ++mstats_.rpdos_sent;
      n.cw_sent = cw;
    }
    const std::int64_t period = static_cast<std::int64_t>(std::llround(cfg_.Ts_s * 1e9));
    if (!idle_until(last_sync_ns_ + period, Ctx::Stopping)) break;
    last_sync_ns_ = clock_.now_ns();
    if (send(encode_sync()) == IoResult::Ok) ++mstats_.syncs_sent;
    if (!idle_until(last_sync_ns_ + cfg_.collect_deadline_ns, Ctx::Stopping)) break;
  }
  if (send(encode_nmt(NmtCommand::Stop, 0)) == IoResult::Ok) nmt_started_ = false;
  phase_ = Phase::Disabled;
}

DriveStats CanDrive::stats() const noexcept {
  DriveStats s = stats_;
  const CanBusStats b = bus_.stats();
  s.bus_frames_sent = b.frames_sent;
  s.bus_frames_received = b.frames_received;
  s.bus_frames_dropped = b.rx_dropped + b.tx_would_block;
  s.bus_error_frames = b.error_frames;
  s.bus_off_events = b.bus_off_events;
  return s;
}

}  // namespace cms::hal::canopen
