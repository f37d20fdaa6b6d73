// SimRobot: NMT, heartbeat, SDO server, CiA 402 and the SYNC cycle of six simulated
// drives (protocol, "What the simulated drive does"); fixed storage, no allocation.
#include "cms/host_sim/sim_robot.hpp"

#include <algorithm>
#include <cinttypes>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <limits>

namespace cms::host_sim {
namespace {

namespace co = hal::canopen;
using co::Cia402State;
using co::NmtState;

constexpr std::int64_t kNever = std::numeric_limits<std::int64_t>::max();
constexpr std::int64_t kNsPerMs = 1'000'000;
constexpr double kNsPerS = 1e9;
//! Frames handled per service() call at most, so a flood cannot starve the timers.
constexpr int kMaxFramesPerService = 4096;
//! Repeated complaints (malformed frames, refused sends) are logged this often, then counted only.
constexpr std::uint64_t kMaxLoggedComplaints = 10;
//! The plant never refuses: the drive's own checks (check_target) come first and
//! know the margin, the joint and the EMCY to raise.
constexpr double kWideOpenRad = 1e12;
constexpr double kWideOpenRadPerS = 1e15;
//! Slack of the position and step checks on top of one count (see check_target).
constexpr double kProtectionSlackRad = 1e-9;

// CiA 301 error register 0x1001 bits.
constexpr std::uint8_t kErrRegGeneric = 0x01;
constexpr std::uint8_t kErrRegCommunication = 0x10;
constexpr std::uint8_t kErrRegProfile = 0x20;

//! 0x60C2 for a period: the largest exponent in [-6, 0] that makes it a whole mantissa <= 255.
void interpolation_period_of(double Ts_s, OdValues& od) noexcept {
  for (int e = 0; e >= -6; --e) {
    const double m = Ts_s / std::pow(10.0, e);
    const double r = std::round(m);
    if (r >= 1.0 && r <= 255.0 && std::fabs(m - r) <= 1e-9 * r) {
      od.ip_mantissa = static_cast<std::uint8_t>(r);
      od.ip_exponent = static_cast<std::int8_t>(e);
      return;
    }
  }
  od.ip_mantissa = 12;  // the protocol's period when Ts has no exact 0x60C2 form
  od.ip_exponent = -3;
}

void put_u32(hal::CanFrame& f, std::size_t at, std::uint32_t v) noexcept {
  for (std::size_t i = 0; i < 4; ++i) f.data[at + i] = static_cast<std::uint8_t>((v >> (8 * i)) & 0xFFU);
}

const char* nmt_name(NmtState s) noexcept {
  switch (s) {
    case NmtState::BootUp: return "initialising";
    case NmtState::Stopped: return "stopped";
    case NmtState::Operational: return "operational";
    case NmtState::PreOperational: return "pre-operational";
  }
  return "?";
}

const char* nmt_command_name(co::NmtCommand c) noexcept {
  switch (c) {
    case co::NmtCommand::Start: return "start";
    case co::NmtCommand::Stop: return "stop";
    case co::NmtCommand::PreOperational: return "enter pre-operational";
    case co::NmtCommand::ResetNode: return "reset node";
    case co::NmtCommand::ResetCommunication: return "reset communication";
  }
  return "?";
}

//! CiA 301: EMCY may be produced in pre-operational and operational, not when stopped.
bool emcy_allowed(NmtState s) noexcept { return s == NmtState::PreOperational || s == NmtState::Operational; }

}  // namespace

SimRobot::SimRobot(hal::CanBus& bus, hal::MonoClock& clock, const SimRobotConfig& cfg) noexcept
    : bus_(bus), clock_(clock), cfg_(cfg) {
  valid_ = validate(cfg_, config_error_.data(), config_error_.size());
  if (!valid_) return;
  config_error_[0] = '\0';
  rng_ = cfg_.faults.seed;
  rng_order_ = cfg_.faults.seed ^ 0xD1B54A32D192ED03ULL;
  const hal::SimDriveConfig plant = plant_config();
  for (int j = 0; j < kNodes; ++j) {
    Node& n = nodes_[static_cast<std::size_t>(j)];
    n.id = static_cast<std::uint8_t>(cfg_.node_base + j);
    // One SimDrive per node: a drive faults, holds or enables on its own. Joint j
    // of plant j is the one that moves; the others stay at the start.
    n.plant.emplace(plant);
    n.q_rad = cfg_.q_start_rad(j);
    n.prev_target_rad = n.q_rad;
  }
}

// --- helpers -------------------------------------------------------------------

hal::SimDriveConfig SimRobot::plant_config() const noexcept {
  hal::SimDriveConfig plant;
  plant.Ts_s = cfg_.Ts_s;
  plant.delay_s = cfg_.delay_s;
  plant.q_start_rad = cfg_.q_start_rad;
  plant.limits.q_min_rad = core::Vec6::Constant(-kWideOpenRad);
  plant.limits.q_max_rad = core::Vec6::Constant(kWideOpenRad);
  plant.limits.qd_max_rad_s = core::Vec6::Constant(kWideOpenRadPerS);
  return plant;
}

void SimRobot::event(std::int64_t now, std::uint8_t node, const char* fmt, ...) noexcept {
  if (observer_ == nullptr) return;
  char text[256];
  va_list args;
  va_start(args, fmt);
  const int written = std::vsnprintf(text, sizeof text, fmt, args);
  va_end(args);
  if (written < 0) text[0] = '\0';
  observer_->on_event(now, node, text);
}

int SimRobot::joint_of(std::uint8_t node_id) const noexcept {
  const int j = static_cast<int>(node_id) - static_cast<int>(cfg_.node_base);
  return j >= 0 && j < kNodes ? j : -1;
}

std::int64_t SimRobot::at_ns(double at_s) const noexcept {
  return first_sync_ns_.value_or(0) + std::llround(at_s * kNsPerS);
}

bool SimRobot::after(double at_s, std::int64_t now) const noexcept {
  return at_s >= 0.0 && first_sync_ns_.has_value() && now >= at_ns(at_s);
}

bool SimRobot::silent(std::int64_t now) const noexcept { return after(cfg_.faults.silent_at_s, now); }

bool SimRobot::node_silent(int j, std::int64_t now) const noexcept {
  const double at_s = cfg_.faults.silent_node_at_s[static_cast<std::size_t>(j)];
  return at_s >= 0.0 && powered_ && now >= power_on_ns_ + std::llround(at_s * kNsPerS);
}

bool SimRobot::heartbeat_stopped(int j, std::int64_t now) const noexcept {
  return after(cfg_.faults.no_heartbeat_at_s[static_cast<std::size_t>(j)], now);
}

bool SimRobot::tpdo_stopped(int j, std::int64_t now) const noexcept {
  return after(cfg_.faults.stop_tpdo_at_s[static_cast<std::size_t>(j)], now);
}

std::int64_t SimRobot::watchdog_ns(const Node& n) const noexcept {
  // Trips when more than the allowed periods have passed (a SYNC exactly on time is fine).
  const double period_ns = interpolation_period_s(n.od) * kNsPerS;
  return n.watchdog_sync_ns + std::llround(cfg_.sync_watchdog_periods * period_ns) + 1;
}

double SimRobot::plant_q(const Node& n, int j) const noexcept { return n.plant->plant_position_rad()(j); }

std::int32_t SimRobot::to_counts(int j, double q_rad) const noexcept {
  // Inverse of protocol "Position units": counts = offset + sign q counts_per_rad.
  const co::JointUnits& u = cfg_.units[static_cast<std::size_t>(j)];
  const double c = static_cast<double>(u.zero_offset_counts) + u.sign * q_rad * u.counts_per_rad;
  constexpr double lo = std::numeric_limits<std::int32_t>::min();
  constexpr double hi = std::numeric_limits<std::int32_t>::max();
  if (!(c >= lo)) return std::numeric_limits<std::int32_t>::min();
  if (c > hi) return std::numeric_limits<std::int32_t>::max();
  return static_cast<std::int32_t>(std::llround(c));
}

double SimRobot::to_rad(int j, std::int32_t counts) const noexcept {
  const co::JointUnits& u = cfg_.units[static_cast<std::size_t>(j)];
  return u.sign * static_cast<double>(static_cast<std::int64_t>(counts) - u.zero_offset_counts) / u.counts_per_rad;
}

double SimRobot::draw() noexcept {
  // splitmix64: tiny, seedable with any value, and the same sequence everywhere.
  rng_ += 0x9E3779B97F4A7C15ULL;
  std::uint64_t z = rng_;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  z ^= z >> 31;
  return static_cast<double>(z >> 11) * 0x1.0p-53;
}

double SimRobot::draw_order() noexcept {
  rng_order_ += 0x9E3779B97F4A7C15ULL;
  std::uint64_t z = rng_order_;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  z ^= z >> 31;
  return static_cast<double>(z >> 11) * 0x1.0p-53;
}

bool SimRobot::send(const hal::CanFrame& f, std::int64_t now) noexcept {
  // Every frame the robot sends is one of its nodes' (the node-ID in the low 7 bits).
  const int from = joint_of(static_cast<std::uint8_t>(f.id & 0x7FU));
  if (silent(now) || (from >= 0 && node_silent(from, now))) {
    ++stats_.frames_suppressed;
    return false;
  }
  const hal::IoResult r = bus_.send(f);
  if (r == hal::IoResult::Ok) return true;
  ++stats_.tx_failures;
  if (stats_.tx_failures <= kMaxLoggedComplaints) {
    event(now, 0, "send of frame 0x%03" PRIX32 " %s%s", f.id,
          r == hal::IoResult::WouldBlock ? "refused (TX queue full)" : "failed",
          stats_.tx_failures == kMaxLoggedComplaints ? "; further send failures are only counted" : "");
  }
  return false;
}

NodeView SimRobot::node(int joint) const noexcept {
  NodeView v;
  if (joint < 0 || joint >= kNodes) return v;
  const Node& n = nodes_[static_cast<std::size_t>(joint)];
  v.node_id = n.id;
  v.alive = n.alive;
  v.nmt = n.nmt;
  v.state = n.cia.state();
  v.following = n.following;
  v.q_rad = n.plant ? plant_q(n, joint) : 0.0;
  v.heartbeat_ms = n.od.heartbeat_ms;
  v.last_emcy = n.last_emcy;
  v.fault_text = n.fault_text.data();
  return v;
}

// --- start-up ------------------------------------------------------------------

void SimRobot::power_on(std::int64_t now_ns) noexcept {
  if (!valid_ || powered_) return;
  powered_ = true;
  power_on_ns_ = now_ns;
  for (int j = 0; j < kNodes; ++j) {
    Node& n = nodes_[static_cast<std::size_t>(j)];
    if (core::has_joint(cfg_.faults.never_boot, j)) {
      event(now_ns, n.id, "node %u never boots (--no-boot): no boot-up, heartbeat or SDO answer",
            static_cast<unsigned>(n.id));
      continue;
    }
    boot(n, now_ns, true);
  }
}

void SimRobot::boot(Node& n, std::int64_t now, bool reset_application) noexcept {
  const int j = joint_of(n.id);
  if (reset_application) {
    // Power-on / reset node: the application starts over; the arm stays where it is.
    if (n.following) n.plant->disable();
    n.following = false;
    n.cia = co::Cia402Machine{};
    n.cia.boot();
    const OdValues fresh{};
    n.od = fresh;
    interpolation_period_of(cfg_.Ts_s, n.od);
    n.have_target = false;
    n.prev_target_rad = plant_q(n, j);
    n.watchdog_armed = false;
    n.error_register = 0;
    n.last_emcy = 0;
  }
  n.od.heartbeat_ms = cfg_.heartbeat_ms;  // communication parameters back to their defaults
  n.drop_run = 0;  // --max-drop-burst counts from the (re)start
  n.alive = true;
  n.nmt = NmtState::PreOperational;
  if (send(co::encode_heartbeat(n.id, NmtState::BootUp), now)) ++stats_.boot_ups;
  n.next_heartbeat_ns = now + static_cast<std::int64_t>(n.od.heartbeat_ms) * kNsPerMs;
  event(now, n.id, "node %u: boot-up (%s), pre-operational", static_cast<unsigned>(n.id),
        reset_application ? "application and communication reset" : "communication reset");
}

// --- frames --------------------------------------------------------------------

void SimRobot::handle(const hal::CanFrame& f, std::int64_t now) noexcept {
  if (hal::is_error(f)) {
    ++stats_.error_frames;
    event(now, 0, "bus error report 0x%03" PRIX32 "%s", f.error,
          (f.error & hal::kCanErrBusOff) != 0U ? " (bus-off)" : "");
    return;
  }
  const co::Classified c = co::classify(f.id);
  switch (c.kind) {
    case co::FrameKind::Nmt: on_nmt(f, now); return;
    case co::FrameKind::Sync:
      if (co::is_sync(f)) {
        on_sync(now);
      } else {
        ++stats_.malformed_frames;
        if (stats_.malformed_frames <= kMaxLoggedComplaints) {
          event(now, 0, "SYNC frame with %u data bytes ignored (protocol: 0 bytes)", static_cast<unsigned>(f.len));
        }
      }
      return;
    case co::FrameKind::Rpdo1:
    case co::FrameKind::SdoRequest: {
      const int j = joint_of(c.node);
      if (j < 0) {
        ++stats_.foreign_frames;
        return;
      }
      Node& n = nodes_[static_cast<std::size_t>(j)];
      if (c.kind == co::FrameKind::Rpdo1) {
        on_rpdo(n, f, now);
      } else {
        on_sdo(n, f, now);
      }
      return;
    }
    case co::FrameKind::Heartbeat: {
      co::Heartbeat hb;
      if (c.node == co::kControllerNodeId && co::decode_heartbeat(f, hb)) {
        ++stats_.controller_heartbeats;
      } else {
        ++stats_.foreign_frames;
      }
      return;
    }
    default: ++stats_.foreign_frames; return;
  }
}

void SimRobot::on_nmt(const hal::CanFrame& f, std::int64_t now) noexcept {
  co::NmtFrame m;
  if (!co::decode_nmt(f, m)) {
    ++stats_.malformed_frames;
    if (stats_.malformed_frames <= kMaxLoggedComplaints) {
      event(now, 0, "NMT frame of %u bytes [%02X %02X] ignored (not a protocol command)",
            static_cast<unsigned>(f.len), f.data[0], f.data[1]);
    }
    return;
  }
  bool addressed = false;
  for (Node& n : nodes_) {
    if (!n.alive || (m.node != 0 && m.node != n.id)) continue;
    addressed = true;
    const NmtState before = n.nmt;
    switch (m.command) {
      case co::NmtCommand::Start: n.nmt = NmtState::Operational; break;
      case co::NmtCommand::Stop: n.nmt = NmtState::Stopped; break;
      case co::NmtCommand::PreOperational: n.nmt = NmtState::PreOperational; break;
      case co::NmtCommand::ResetNode: boot(n, now, true); continue;
      case co::NmtCommand::ResetCommunication: boot(n, now, false); continue;
    }
    if (n.nmt != before) {
      event(now, n.id, "node %u: NMT %s: %s -> %s", static_cast<unsigned>(n.id), nmt_command_name(m.command),
            nmt_name(before), nmt_name(n.nmt));
    }
  }
  if (addressed) ++stats_.nmt_commands;
}

void SimRobot::apply_controlword(Node& n, std::uint16_t cw, std::int64_t now) noexcept {
  const Cia402State before = n.cia.state();
  n.od.controlword = cw;
  const Cia402State after_cw = n.cia.on_controlword(cw);
  if (after_cw == before) return;
  event(now, n.id, "node %u: controlword 0x%04X: %s -> %s", static_cast<unsigned>(n.id), cw, co::to_string(before),
        co::to_string(after_cw));
  if (before == Cia402State::Fault) {
    // CiA 301: the error is gone, say so with an EMCY "error reset".
    n.error_register = 0;
    n.last_emcy = co::kEmcyNoError;
    if (emcy_allowed(n.nmt) && send(co::encode_emcy(n.id, co::kEmcyNoError, 0), now)) ++stats_.emcys_sent;
  }
}

void SimRobot::on_rpdo(Node& n, const hal::CanFrame& f, std::int64_t now) noexcept {
  if (!n.alive) return;
  if (n.nmt != NmtState::Operational) {
    ++stats_.rpdos_ignored;  // CiA 301: PDOs only in operational
    return;
  }
  co::Pdo1 p;
  if (!co::decode_rpdo1(f, p)) {
    ++stats_.malformed_frames;
    if (stats_.malformed_frames <= kMaxLoggedComplaints) {
      event(now, n.id, "node %u: RPDO1 of %u bytes ignored (protocol: 6)", static_cast<unsigned>(n.id),
            static_cast<unsigned>(f.len));
    }
    return;
  }
  ++stats_.rpdos;
  // The controlword acts now (the statusword of the next TPDO shows it); the target
  // is latched and taken at the next SYNC (protocol, "Frames": RPDO1).
  n.od.target_counts = p.position_counts;
  n.have_target = true;
  apply_controlword(n, p.word, now);
}

void SimRobot::on_sdo(Node& n, const hal::CanFrame& f, std::int64_t now) noexcept {
  // CiA 301: no SDO in stopped; a dead node answers nothing.
  if (!n.alive || n.nmt == NmtState::Stopped) return;
  const int j = joint_of(n.id);
  if (f.len != 8) {
    ++stats_.malformed_frames;
    if (stats_.malformed_frames <= kMaxLoggedComplaints) {
      event(now, n.id, "node %u: SDO request of %u bytes ignored (CiA 301: 8)", static_cast<unsigned>(n.id),
            static_cast<unsigned>(f.len));
    }
    return;
  }
  ++stats_.sdo_requests;
  co::SdoRequest r;
  std::uint32_t abort = 0;
  std::uint16_t index = 0;
  std::uint8_t sub = 0;
  if (!co::decode_sdo_request(f, r)) {
    if ((f.data[0] >> 5) == 4) {
      event(now, n.id, "node %u: SDO transfer aborted by the client", static_cast<unsigned>(n.id));
      return;  // a client's abort is not answered
    }
    index = static_cast<std::uint16_t>(f.data[1] | (f.data[2] << 8));
    sub = f.data[3];
    abort = co::kSdoAbortUnknownCommand;  // segmented, block or unknown: expedited only
  } else {
    index = r.index;
    sub = r.sub;
    if (r.download) {
      for (std::size_t i = 0; i < cfg_.faults.n_sdo_abort; ++i) {
        const SdoAbortInjection& a = cfg_.faults.sdo_abort[i];
        if (a.joint == j && a.index == r.index) abort = a.code;
      }
    }
  }
  if (abort == 0 && r.download) {
    OdWrite changed = OdWrite::None;
    abort = od_write(n.od, index, sub, r.value, r.size_bytes, changed);
    if (abort == 0) {
      if (send(co::encode_sdo_download_ack(n.id, index, sub), now)) {
        event(now, n.id, "node %u: SDO write 0x%04X:%02X := 0x%" PRIX32, static_cast<unsigned>(n.id), index, sub,
              r.value);
      }
      switch (changed) {
        case OdWrite::Heartbeat:
          // The producer restarts with the new period (0: off).
          n.next_heartbeat_ns = now + static_cast<std::int64_t>(n.od.heartbeat_ms) * kNsPerMs;
          break;
        case OdWrite::Controlword: apply_controlword(n, n.od.controlword, now); break;
        case OdWrite::Target: n.have_target = true; break;
        default: break;
      }
      return;
    }
  } else if (abort == 0) {
    n.od.statusword = n.cia.statusword();
    n.od.position_counts = to_counts(j, plant_q(n, j));
    std::uint32_t value = 0;
    std::uint8_t size = 0;
    abort = od_read(n.od, index, sub, value, size);
    if (abort == 0) {
      send(co::encode_sdo_upload_reply(n.id, index, sub, value, size), now);
      return;
    }
  }
  ++stats_.sdo_aborts;
  send(co::encode_sdo_abort(n.id, index, sub, abort), now);
  event(now, n.id, "node %u: SDO abort 0x%08" PRIX32 " (%s) %s 0x%04X:%02X", static_cast<unsigned>(n.id), abort,
        co::sdo_abort_text(abort), r.download ? "writing" : "reading", index, sub);
}

// --- the SYNC cycle --------------------------------------------------------------

void SimRobot::arm_lag(Node& n, int j, std::int64_t now) noexcept {
  const auto js = static_cast<std::size_t>(j);
  const double at_s = cfg_.faults.lag_at_s[js];
  // The plant counts a cycle per write, one per SYNC it follows, and none during the
  // CiA 402 power-up SYNCs before: T after the first SYNC becomes a cycle only now. A plant
  // never written to is still at q_start, so building it anew loses nothing (no heap).
  if (at_s < 0.0 || n.plant->cycle() != 0) return;
  // Whole nanoseconds: T on a SYNC must not become the SYNC after it by a rounding error.
  const std::int64_t period_ns = std::max<std::int64_t>(1, std::llround(interpolation_period_s(n.od) * kNsPerS));
  const std::int64_t until_ns = at_ns(at_s) - now;
  const std::int64_t ahead = until_ns <= 0 ? 0 : (until_ns + period_ns - 1) / period_ns;
  hal::SimDriveConfig c = plant_config();
  c.lag_joint = j + 1;
  // This SYNC's write is cycle 1; the SYNC `ahead` periods later is the first at or after T.
  c.lag_from_cycle = 1 + ahead;
  c.lag_time_constant_s = cfg_.faults.lag_time_constant_s[js];
  n.plant.emplace(c);
  n.lag_from_cycle = c.lag_from_cycle;
}

bool SimRobot::check_target(Node& n, int j, double target, std::int64_t now) noexcept {
  // One count of slack: the master rounds a target it put exactly on a limit to
  // the nearest count, which may lie up to half a count beyond it.
  const double tol = 1.0 / cfg_.units[static_cast<std::size_t>(j)].counts_per_rad + kProtectionSlackRad;
  const double q_min = cfg_.limits.q_min_rad(j);
  const double q_max = cfg_.limits.q_max_rad(j);
  const bool above = target > q_max + tol;
  const bool below = target < q_min - tol;
  std::uint8_t vendor[4];
  const auto counts = static_cast<std::uint32_t>(n.od.target_counts);
  for (std::size_t i = 0; i < 4; ++i) vendor[i] = static_cast<std::uint8_t>((counts >> (8 * i)) & 0xFFU);
  char why[kTextSize];
  if (above || below) {
    ++stats_.limit_violations;
    const double limit = above ? q_max : q_min;
    std::snprintf(why, sizeof why, "target %.4f deg beyond %s %.4f deg (by %.3g deg)", core::rad2deg(target),
                  above ? "q_max" : "q_min", core::rad2deg(limit), core::rad2deg(std::fabs(target - limit)));
    if (cfg_.faults.fault_on_limit) {
      ++stats_.protection_faults;
      fault(n, co::kEmcyPositionLimit, kErrRegGeneric | kErrRegProfile, vendor, now, why);
      return false;
    }
    event(now, n.id, "node %u: %s; followed (--no-limit-fault)", static_cast<unsigned>(n.id), why);
  }
  const double period = interpolation_period_s(n.od);
  const double qd_max = cfg_.limits.qd_max_rad_s(j);
  const double step = std::fabs(target - n.prev_target_rad);
  if (step > period * qd_max * (1.0 + cfg_.velocity_margin) + tol) {
    ++stats_.limit_violations;
    std::snprintf(why, sizeof why, "step %.4f deg in %.1f ms = %.2f deg/s beyond qd_max %.2f deg/s (+%.0f %%)",
                  core::rad2deg(step), period * 1e3, core::rad2deg(step / period), core::rad2deg(qd_max),
                  cfg_.velocity_margin * 100.0);
    if (cfg_.faults.fault_on_limit) {
      ++stats_.protection_faults;
      fault(n, co::kEmcyVelocityLimit, kErrRegGeneric | kErrRegProfile, vendor, now, why);
      return false;
    }
    event(now, n.id, "node %u: %s; followed (--no-limit-fault)", static_cast<unsigned>(n.id), why);
  }
  return true;
}

void SimRobot::fault(Node& n, std::uint16_t code, std::uint8_t reg, const std::uint8_t* vendor4, std::int64_t now,
                     const char* why, bool emcy) noexcept {
  // The drive holds where it is (the plant freezes at its current position).
  if (n.following) n.plant->disable();
  n.following = false;
  n.watchdog_armed = false;
  n.cia.raise_fault();
  n.error_register = reg;
  n.last_emcy = code;
  ++stats_.faults;
  if (!emcy) {
    std::snprintf(n.fault_text.data(), n.fault_text.size(), "%s", why);
  } else {
    std::snprintf(n.fault_text.data(), n.fault_text.size(), "%s: EMCY 0x%04X (%s)", why, code, co::emcy_text(code));
  }
  if (emcy && emcy_allowed(n.nmt)) {
    hal::CanFrame f = co::encode_emcy(n.id, code, reg);
    if (vendor4 != nullptr) std::memcpy(&f.data[3], vendor4, 4);
    if (send(f, now)) ++stats_.emcys_sent;
  }
  event(now, n.id, "node %u: %s, fault", static_cast<unsigned>(n.id), n.fault_text.data());
}

void SimRobot::sync_node(Node& n, int j, std::int64_t now, SyncRecord& rec) noexcept {
  const auto js = static_cast<std::size_t>(j);
  rec.nmt[js] = n.alive ? n.nmt : NmtState::BootUp;
  n.q_rad = plant_q(n, j);  // a drive that does not follow holds: its plant is frozen
  if (n.alive) {
    const bool want = n.nmt == NmtState::Operational && n.cia.operation_enabled() && n.od.mode_display == co::kModeCsp;
    if (want) {
      if (!n.following) {
        arm_lag(n, j, now);
        // CSP bring-up: the plant's history starts where the arm is (SimDrive::enable).
        n.plant->enable();
        n.following = true;
        n.prev_target_rad = plant_q(n, j);
        event(now, n.id, "node %u: following targets from %.4f deg", static_cast<unsigned>(n.id),
              core::rad2deg(n.prev_target_rad));
      }
      // A node without a new RPDO keeps its last target; before the first one it holds.
      const double target = n.have_target ? to_rad(j, n.od.target_counts) : n.prev_target_rad;
      if (check_target(n, j, target, now)) {
        // The loop's order, one cycle per SYNC: the target written after SYNC k is
        // target_{k+1}; read() then gives q(t_{k+1}) = p(t_{k+1} - delay).
        core::Vec6 t = cfg_.q_start_rad;
        t(j) = target;
        n.plant->write(t);
        n.prev_target_rad = target;
        hal::JointMeasurement m;
        n.plant->read(m);
        n.q_rad = m.q_rad(j);  // the measurement of this cycle, as the loop's read() gets it
        rec.following = static_cast<core::JointMask>(rec.following | (1U << js));
        if (static_cast<std::int64_t>(n.plant->cycle()) == n.lag_from_cycle) {
          event(now, n.id, "node %u: joint %d stops following its target at %.4f deg (--lag-joint, time constant %g s)",
                static_cast<unsigned>(n.id), j + 1, core::rad2deg(n.q_rad), cfg_.faults.lag_time_constant_s[js]);
        }
      }
    } else if (n.following) {
      n.plant->disable();  // holds at the position of the last SYNC
      n.following = false;
      n.q_rad = plant_q(n, j);
      event(now, n.id, "node %u: holding at %.4f deg (%s)", static_cast<unsigned>(n.id),
            core::rad2deg(n.q_rad), co::to_string(n.cia.state()));
    }
    // The watchdog watches only a drive that follows SYNCs (armed by one seen enabled).
    n.watchdog_armed = n.nmt == NmtState::Operational && n.cia.operation_enabled();
    n.watchdog_sync_ns = now;
  }
  rec.q_rad(j) = n.q_rad;
  rec.target_rad(j) = n.alive && n.have_target ? to_rad(j, n.od.target_counts)
                                               : std::numeric_limits<double>::quiet_NaN();
  rec.state[js] = n.cia.state();
}

void SimRobot::tpdo_withheld(Node& n, std::int64_t now) noexcept {
  ++stats_.tpdos_stopped;
  if (n.tpdo_stop_logged) return;
  n.tpdo_stop_logged = true;
  event(now, n.id, "node %u: TPDO1 stopped (--stop-tpdo); heartbeats and the rest go on",
        static_cast<unsigned>(n.id));
}

void SimRobot::send_tpdo(Node& n, std::int64_t now) noexcept {
  const int j = joint_of(n.id);
  const hal::CanFrame f = co::encode_tpdo1(n.id, n.cia.statusword(), to_counts(j, n.q_rad));
  const FaultInjection& inj = cfg_.faults;
  // One draw per TPDO1 due, whatever becomes of it: the drops of every other node are
  // the same with or without --stop-tpdo, and --max-drop-burst only removes drops.
  const bool drawn = inj.drop_tpdo_fraction > 0.0 && draw() < inj.drop_tpdo_fraction;
  // Their own stream, a draw per TPDO1 due for each option given: same seed, same frames.
  const bool hold = inj.reorder_tpdo_fraction > 0.0 && draw_order() < inj.reorder_tpdo_fraction;
  const bool twice = inj.duplicate_tpdo_fraction > 0.0 && draw_order() < inj.duplicate_tpdo_fraction;
  const bool held_before = n.held;
  n.held = false;
  if (tpdo_stopped(j, now)) {
    if (held_before) tpdo_withheld(n, now);
    tpdo_withheld(n, now);
    return;
  }
  // The one held back at the previous SYNC: after this SYNC (and after the TPDO1 of the nodes
  // sent before this one), right before this SYNC's own.
  if (held_before) emit_tpdo(n.held_frame, now);
  if (drawn) {
    if (inj.max_drop_burst == 0 || n.drop_run < inj.max_drop_burst) {
      ++n.drop_run;
      ++stats_.tpdos_dropped;
      return;
    }
    ++stats_.drops_skipped;  // one more would exceed the burst: sent instead
  }
  n.drop_run = 0;
  if (hold && !held_before) {
    n.held = true;
    n.held_frame = f;
    ++stats_.tpdos_held_back;
    return;
  }
  emit_tpdo(f, now);
  if (twice && emit_tpdo(f, now)) ++stats_.tpdos_duplicated;
}

bool SimRobot::emit_tpdo(const hal::CanFrame& f, std::int64_t now) noexcept {
  const FaultInjection& inj = cfg_.faults;
  if (inj.delay_tpdo_ns > 0 && after(inj.delay_tpdo_at_s, now)) {
    if (pending_size_ == kTpdoQueue) {
      ++stats_.tpdos_dropped;
      return false;
    }
    pending_[(pending_head_ + pending_size_) % kTpdoQueue] = PendingTpdo{now + inj.delay_tpdo_ns, f};
    ++pending_size_;
    ++stats_.tpdos_delayed;
    return true;
  }
  if (!send(f, now)) return false;
  ++stats_.tpdos_sent;
  return true;
}

void SimRobot::on_sync(std::int64_t now) noexcept {
  ++stats_.syncs;
  if (!first_sync_ns_) {
    first_sync_ns_ = now;
    event(now, 0, "first SYNC (injected fault times count from here)");
  }
  last_sync_ns_ = now;
  SyncRecord rec;
  rec.t_ns = now;
  rec.sync = stats_.syncs - 1;
  for (int j = 0; j < kNodes; ++j) sync_node(nodes_[static_cast<std::size_t>(j)], j, now, rec);
  // Sampled at the SYNC, sent right after it (transmission type 1), in node order
  // (--reorder-tpdo: now and then in reverse).
  const bool reverse = cfg_.faults.reorder_tpdo_fraction > 0.0 && draw_order() < cfg_.faults.reorder_tpdo_fraction;
  if (reverse) ++stats_.syncs_reversed;
  for (int k = 0; k < kNodes; ++k) {
    Node& n = nodes_[static_cast<std::size_t>(reverse ? kNodes - 1 - k : k)];
    if (n.alive && n.nmt == NmtState::Operational) send_tpdo(n, now);
  }
  if (observer_ != nullptr) observer_->on_sync(rec);
}

// --- timed production --------------------------------------------------------------

void SimRobot::produce(std::int64_t now) noexcept {
  if (!silent_logged_ && silent(now)) {
    silent_logged_ = true;
    event(now, 0, "all nodes fall silent (--silent-at): no frame is sent from now on");
  }
  const FaultInjection& inj = cfg_.faults;
  for (std::size_t i = 0; i < inj.n_emcy; ++i) {
    const EmcyInjection& e = inj.emcy[i];
    if (emcy_done_[i] || !after(e.at_s, now)) continue;
    emcy_done_[i] = true;
    Node& n = nodes_[static_cast<std::size_t>(e.joint)];
    if (n.alive) fault(n, e.code, kErrRegGeneric, nullptr, now, "injected EMCY (--emcy)");
  }
  for (int j = 0; j < kNodes; ++j) {
    Node& n = nodes_[static_cast<std::size_t>(j)];
    if (!n.fault_statusword_done && after(inj.fault_statusword_at_s[static_cast<std::size_t>(j)], now)) {
      n.fault_statusword_done = true;
      // No EMCY: the statusword of its next TPDO1 is all the master hears.
      if (n.alive) {
        fault(n, co::kEmcyInjected, kErrRegGeneric, nullptr, now,
              "injected fault (--fault-statusword): statusword 0x0008, no EMCY sent", false);
      }
    }
    if (!n.silent_logged && node_silent(j, now)) {
      n.silent_logged = true;
      event(now, n.id, "node %u falls silent (--silent-node): no frame from it from now on",
            static_cast<unsigned>(n.id));
    }
  }
  for (Node& n : nodes_) {
    if (!n.alive || !n.watchdog_armed) continue;
    if (n.nmt != NmtState::Operational || !n.cia.operation_enabled()) {
      n.watchdog_armed = false;
      continue;
    }
    if (now < watchdog_ns(n)) continue;
    // Protocol: no SYNC for 3 periods -> quick stop and EMCY.
    n.watchdog_armed = false;
    ++stats_.watchdog_trips;
    n.cia.on_controlword(hal::canopen::kCwQuickStop);
    if (n.following) n.plant->disable();
    n.following = false;
    n.error_register = kErrRegGeneric | kErrRegCommunication;
    n.last_emcy = co::kEmcySyncWatchdog;
    const std::int64_t since_us = (now - n.watchdog_sync_ns) / 1000;
    std::snprintf(n.fault_text.data(), n.fault_text.size(),
                  "no SYNC for %.1f ms (watchdog %d periods of %.1f ms): EMCY 0x%04X (%s), quick stop",
                  static_cast<double>(since_us) * 1e-3, cfg_.sync_watchdog_periods,
                  interpolation_period_s(n.od) * 1e3, co::kEmcySyncWatchdog, co::emcy_text(co::kEmcySyncWatchdog));
    hal::CanFrame f = co::encode_emcy(n.id, co::kEmcySyncWatchdog, n.error_register);
    put_u32(f, 3, static_cast<std::uint32_t>(since_us > 0xFFFFFFFF ? 0xFFFFFFFF : since_us));
    if (send(f, now)) ++stats_.emcys_sent;
    event(now, n.id, "node %u: %s", static_cast<unsigned>(n.id), n.fault_text.data());
  }
  while (pending_size_ > 0 && pending_[pending_head_].release_ns <= now) {
    const hal::CanFrame& f = pending_[pending_head_].frame;
    const int j = joint_of(static_cast<std::uint8_t>(f.id - co::kCobTpdo1));
    // --stop-tpdo means none on the bus from T on, also one sampled before T but held back.
    if (j >= 0 && tpdo_stopped(j, now)) {
      tpdo_withheld(nodes_[static_cast<std::size_t>(j)], now);
    } else if (send(f, now)) {
      ++stats_.tpdos_sent;
    }
    pending_head_ = (pending_head_ + 1) % kTpdoQueue;
    --pending_size_;
  }
  for (int j = 0; j < kNodes; ++j) {
    Node& n = nodes_[static_cast<std::size_t>(j)];
    if (!n.alive || n.od.heartbeat_ms == 0 || now < n.next_heartbeat_ns) continue;
    if (!heartbeat_stopped(j, now)) {
      if (send(co::encode_heartbeat(n.id, n.nmt), now)) ++stats_.heartbeats_sent;
    } else if (!n.heartbeat_stop_logged) {
      n.heartbeat_stop_logged = true;
      event(now, n.id, "node %u: heartbeat stopped (--no-heartbeat)", static_cast<unsigned>(n.id));
    }
    // On the period's grid; a late one (busy host) restarts the grid from now rather
    // than sending the missed ones in a burst.
    const std::int64_t period = static_cast<std::int64_t>(n.od.heartbeat_ms) * kNsPerMs;
    n.next_heartbeat_ns += period;
    if (n.next_heartbeat_ns < now + period / 2) n.next_heartbeat_ns = now + period;
  }
}

// --- driving ---------------------------------------------------------------------

void SimRobot::service(std::int64_t now_ns) noexcept {
  if (!valid_ || in_service_) return;  // a bus that services its peers while we poll must not re-enter
  in_service_ = true;
  if (!powered_) power_on(now_ns);
  hal::CanFrame f;
  for (int i = 0; i < kMaxFramesPerService && bus_.receive(f, now_ns) == hal::IoResult::Ok; ++i) handle(f, now_ns);
  produce(now_ns);
  in_service_ = false;
}

hal::IoResult SimRobot::service_until(std::int64_t deadline_ns) noexcept {
  if (!valid_) return hal::IoResult::Error;
  hal::CanFrame f;
  const hal::IoResult r = bus_.receive(f, deadline_ns);
  const std::int64_t now = clock_.now_ns();
  if (r == hal::IoResult::Ok && !in_service_) {
    in_service_ = true;
    if (!powered_) power_on(now);
    handle(f, now);
    in_service_ = false;
  }
  service(now);
  return r;
}

void SimRobot::loopback_service(void* self, std::int64_t now_ns) noexcept {
  static_cast<SimRobot*>(self)->service(now_ns);
}

std::int64_t SimRobot::next_event_ns() const noexcept {
  if (!valid_ || !powered_) return kNever;
  std::int64_t t = kNever;
  const auto earliest = [&t](std::int64_t x) { t = x < t ? x : t; };
  if (pending_size_ > 0) earliest(pending_[pending_head_].release_ns);
  const FaultInjection& inj = cfg_.faults;
  const bool known = first_sync_ns_.has_value();
  const bool will_be_silent = known && inj.silent_at_s >= 0.0;
  for (int j = 0; j < kNodes; ++j) {
    const Node& n = nodes_[static_cast<std::size_t>(j)];
    if (!n.alive) continue;
    if (n.od.heartbeat_ms > 0) {
      const double stop_s = inj.no_heartbeat_at_s[static_cast<std::size_t>(j)];
      const bool stopped = known && stop_s >= 0.0 && n.next_heartbeat_ns >= at_ns(stop_s);
      const bool hushed = will_be_silent && n.next_heartbeat_ns >= at_ns(inj.silent_at_s);
      if (!stopped && !hushed) earliest(n.next_heartbeat_ns);
    }
    if (n.watchdog_armed && n.nmt == NmtState::Operational && n.cia.operation_enabled()) earliest(watchdog_ns(n));
  }
  if (known) {
    for (std::size_t i = 0; i < inj.n_emcy; ++i) {
      if (!emcy_done_[i]) earliest(at_ns(inj.emcy[i].at_s));
    }
    for (std::size_t j = 0; j < static_cast<std::size_t>(kNodes); ++j) {
      const double at = inj.fault_statusword_at_s[j];
      if (at >= 0.0 && !nodes_[j].fault_statusword_done) earliest(at_ns(at));
    }
    if (!silent_logged_ && inj.silent_at_s >= 0.0) earliest(at_ns(inj.silent_at_s));
  }
  return t;
}

}  // namespace cms::host_sim
