// CanDrive::enable(): the protocol's start-up (boot-up, NMT, expedited SDO configuration,
// NMT start, CiA 402 power-up at target = actual); every failure names node and step.
#include "can_drive_text.hpp"
#include "cms/hal/canopen/can_drive.hpp"
#include "cms/hal/canopen/cia402.hpp"

#include <array>
#include <cinttypes>
#include <cmath>

namespace cms::hal::canopen {
namespace {

//! Ts as 0x60C2's mantissa (u8) and decimal exponent (i8), the smallest exponent
//! magnitude that represents it exactly: 0.012 s = 12 * 10^-3.
bool interpolation_period(double Ts_s, std::uint8_t& mantissa, std::int8_t& exponent) noexcept {
  double scaled = Ts_s;
  for (int e = 0; e >= -9; --e) {
    const double m = std::round(scaled);
    if (m >= 1.0 && m <= 255.0 && std::fabs(scaled - m) <= 1e-9 * m) {
      mantissa = static_cast<std::uint8_t>(m);
      exponent = static_cast<std::int8_t>(e);
      return true;
    }
    scaled *= 10.0;
  }
  return false;
}

std::int32_t sign_extend(std::uint32_t v, std::uint8_t size) noexcept {
  if (size == 1) return static_cast<std::int8_t>(v & 0xFFU);
  if (size == 2) return static_cast<std::int16_t>(v & 0xFFFFU);
  return static_cast<std::int32_t>(v);
}

}  // namespace

IoResult CanDrive::enable() noexcept {
  if (faulted_) {
    ++stats_.errors;
    return IoResult::Error;
  }
  if (phase_ == Phase::Enabled) return IoResult::Ok;
  phase_ = Phase::Starting;
  sync_echo_ = bus_.echo_own(kCobSync);
  nmt_started_ = false;
  hb_watch_ = false;
  sent_anything_ = true;
  nodes_ = {};
  hb_due_ns_ = clock_.now_ns();  // our heartbeat from enable() on

  const auto fail = [&]() noexcept {
    ++stats_.errors;
    return IoResult::Error;
  };
  if (!wait_boot()) return fail();
  if (!send_or_fault(encode_nmt(NmtCommand::PreOperational, 0), "NMT pre-operational")) return fail();
  for (std::size_t i = 0; i < kNodes; ++i) {
    if (!configure_node(i)) return fail();
  }
  hb_watch_ = true;
  if (!send_or_fault(encode_nmt(NmtCommand::Start, 0), "NMT start")) return fail();
  nmt_started_ = true;
  if (!power_up()) return fail();
  phase_ = Phase::Enabled;
  cycle_ = 0;
  return IoResult::Ok;
}

bool CanDrive::wait_boot() noexcept {
  // Protocol, "Start-up": every drive's boot-up or heartbeat.
  const std::int64_t deadline = clock_.now_ns() + cfg_.boot_timeout_ns;
  std::uint32_t seen = 0;
  while (seen != kAllNodes) {
    CanFrame f;
    const IoResult r = wait_frame(f, deadline);
    if (r == IoResult::WouldBlock) break;
    if (r == IoResult::Error) {
      latch(DriveFault::StartupFailed, 0, "%s", "CAN receive failed (bus unusable) waiting for boot-up");
      return false;
    }
    Rx rx;
    dispatch(f, Ctx::Boot, rx);
    if (faulted_) return false;
    for (std::size_t i = 0; i < kNodes; ++i) {
      if (nodes_[i].hb_seen) seen |= 1U << i;
    }
  }
  if (seen == kAllNodes) return true;
  const std::uint32_t missing = kAllNodes & ~seen;
  std::uint8_t first = 0;
  for (std::size_t i = 0; i < kNodes && first == 0; ++i) {
    if ((missing >> i) & 1U) first = node_id(i);
  }
  std::array<char, 48> missing_txt{};
  std::array<char, 48> seen_txt{};
  detail::format_nodes(missing_txt.data(), missing_txt.size(), cfg_.node_base, missing, kNodes);
  detail::format_nodes(seen_txt.data(), seen_txt.size(), cfg_.node_base, seen, kNodes);
  latch(DriveFault::StartupFailed, first, "no boot-up or heartbeat from %s within %.2f s (%s seen)",
        missing_txt.data(), static_cast<double>(cfg_.boot_timeout_ns) * 1e-9, seen_txt.data());
  return false;
}

bool CanDrive::sdo(std::size_t i, const CanFrame& req, const char* step, SdoResponse& resp) noexcept {
  const std::uint8_t node = node_id(i);
  SdoRequest q;
  decode_sdo_request(req, q);
  if (send(req) != IoResult::Ok) {
    latch(DriveFault::StartupFailed, node, "node %u: CAN send of the SDO request failed %s", static_cast<unsigned>(node),
          step);
    return false;
  }
  const std::int64_t deadline = clock_.now_ns() + cfg_.sdo_timeout_ns;
  for (;;) {
    CanFrame f;
    const IoResult r = wait_frame(f, deadline);
    if (r == IoResult::WouldBlock) {
      latch(DriveFault::StartupFailed, node, "node %u: no SDO response within %" PRId64 " ms %s",
            static_cast<unsigned>(node), cfg_.sdo_timeout_ns / 1'000'000, step);
      return false;
    }
    if (r == IoResult::Error) {
      latch(DriveFault::StartupFailed, node, "node %u: CAN receive failed (bus unusable) %s", static_cast<unsigned>(node),
            step);
      return false;
    }
    Rx rx;
    dispatch(f, Ctx::Config, rx);
    if (faulted_) return false;
    if (rx.kind == Rx::Kind::Tpdo) ++mstats_.unexpected_frames;  // no PDOs in pre-operational
    if (rx.kind != Rx::Kind::Sdo) continue;
    if (rx.idx != i || rx.sdo.index != q.index || rx.sdo.sub != q.sub) {
      ++mstats_.unexpected_frames;  // another transfer's answer: not ours
      continue;
    }
    resp = rx.sdo;
    if (resp.kind == SdoResponse::Kind::Abort) {
      latch(DriveFault::StartupFailed, node, "node %u: SDO abort 0x%08" PRIX32 " (%s) %s", static_cast<unsigned>(node),
            resp.value, sdo_abort_text(resp.value), step);
      return false;
    }
    const bool want_ack = q.download;
    if ((resp.kind == SdoResponse::Kind::DownloadAck) != want_ack) {
      latch(DriveFault::StartupFailed, node, "node %u: SDO answer of the wrong kind (%s) %s", static_cast<unsigned>(node),
            want_ack ? "upload reply to a download" : "download ack to an upload", step);
      return false;
    }
    return true;
  }
}

bool CanDrive::configure_node(std::size_t i) noexcept {
  // Protocol, "Start-up", expedited SDO per drive.
  const std::uint8_t node = node_id(i);
  const auto un = static_cast<unsigned>(node);
  std::uint8_t mantissa = 0;
  std::int8_t exponent = 0;
  if (!interpolation_period(cfg_.Ts_s, mantissa, exponent)) {
    latch(DriveFault::StartupFailed, node, "node %u: Ts %g s is not a u8 mantissa times a power of ten (0x60C2)", un,
          cfg_.Ts_s);
    return false;
  }
  std::array<char, 80> step{};
  SdoResponse r;

  detail::say(step.data(), step.size(), "writing 0x%04X:00 (modes of operation := %d)", kObjModesOfOperation, kModeCsp);
  if (!sdo(i, encode_sdo_download(node, kObjModesOfOperation, 0, static_cast<std::uint8_t>(kModeCsp), 1), step.data(), r)) {
    return false;
  }
  detail::say(step.data(), step.size(), "reading 0x%04X:00", kObjModesOfOperationDisplay);
  if (!sdo(i, encode_sdo_upload(node, kObjModesOfOperationDisplay, 0), step.data(), r)) return false;
  const std::int32_t mode = sign_extend(r.value, r.size_bytes == 0 ? 1 : r.size_bytes);
  if (mode != kModeCsp) {
    latch(DriveFault::StartupFailed, node, "node %u: 0x%04X reads %" PRId32 ", expected %d (CSP)", un,
          kObjModesOfOperationDisplay, mode, kModeCsp);
    return false;
  }
  detail::say(step.data(), step.size(), "writing 0x%04X:01 (interpolation period mantissa := %u)", kObjInterpolationPeriod,
              static_cast<unsigned>(mantissa));
  if (!sdo(i, encode_sdo_download(node, kObjInterpolationPeriod, 1, mantissa, 1), step.data(), r)) return false;
  detail::say(step.data(), step.size(), "writing 0x%04X:02 (interpolation period exponent := %d)", kObjInterpolationPeriod,
              static_cast<int>(exponent));
  if (!sdo(i, encode_sdo_download(node, kObjInterpolationPeriod, 2, static_cast<std::uint8_t>(exponent), 1), step.data(), r)) {
    return false;
  }
  detail::say(step.data(), step.size(), "writing 0x%04X:00 (producer heartbeat time := %u ms)", kObjHeartbeatTime,
              static_cast<unsigned>(cfg_.heartbeat_period_ms));
  if (!sdo(i, encode_sdo_download(node, kObjHeartbeatTime, 0, cfg_.heartbeat_period_ms, 2), step.data(), r)) return false;
  // Its heartbeats are watched from here on: the drive knows its period now.
  NodeState& n = nodes_[i];
  const std::int64_t now = clock_.now_ns();
  if (n.hb_last_ns < now) n.hb_last_ns = now;

  detail::say(step.data(), step.size(), "reading 0x%04X:00", kObjPositionActual);
  if (!sdo(i, encode_sdo_upload(node, kObjPositionActual, 0), step.data(), r)) return false;
  if (r.size_bytes != 0 && r.size_bytes != 4) {
    latch(DriveFault::StartupFailed, node, "node %u: 0x%04X:00 answered with %u bytes, expected 4 (i32)", un,
          kObjPositionActual, static_cast<unsigned>(r.size_bytes));
    return false;
  }
  n.actual_counts = static_cast<std::int32_t>(r.value);
  n.target_counts = n.actual_counts;
  // A start outside the range would fault on the very first (holding) target.
  const int j = static_cast<int>(i);
  const double q = counts_to_rad(i, n.actual_counts);
  const double tol = cfg_.protection_tolerance_rad;
  if (!(q >= cfg_.limits.q_min_rad(j) - tol && q <= cfg_.limits.q_max_rad(j) + tol)) {
    latch(DriveFault::StartupFailed, node, "node %u: position %" PRId32 " counts = %.2f deg outside [%.2f, %.2f] deg", un,
          n.actual_counts, core::rad2deg(q), core::rad2deg(cfg_.limits.q_min_rad(j)),
          core::rad2deg(cfg_.limits.q_max_rad(j)));
    return false;
  }
  return true;
}

std::uint16_t CanDrive::power_up_controlword(const NodeState& n) const noexcept {
  if (!n.tpdo_seen) return n.cw_sent;
  const Cia402State s = decode_statusword(n.statusword);
  if (s == Cia402State::Fault) {
    // Fault reset is a rising edge of bit 7 (protocol, "Start-up").
    return (n.cw_sent & kCwFaultReset) != 0 ? kCwDisableVoltage : kCwFaultReset;
  }
  return controlword_toward_enabled(s);  // 0 (disable voltage) where the drive moves by itself
}

bool CanDrive::power_up() noexcept {
  // Protocol, "Start-up": CiA 402 power-up over cyclic SYNCs, target = actual, so
  // enabling never moves a joint.
  const std::int64_t period = static_cast<std::int64_t>(std::llround(cfg_.Ts_s * 1e9));
  const std::int64_t start = clock_.now_ns();
  std::int64_t t = start;
  for (;;) {
    last_sync_ns_ = clock_.now_ns();
    if (!send_or_fault(encode_sync(), "SYNC")) return false;
    ++mstats_.syncs_sent;
    const std::int64_t deadline = last_sync_ns_ + cfg_.collect_deadline_ns;
    std::uint32_t got = 0;
    while (got != kAllNodes) {
      CanFrame f;
      const IoResult r = wait_frame(f, deadline);
      if (r == IoResult::WouldBlock) break;
      if (r == IoResult::Error) {
        latch(DriveFault::StartupFailed, 0, "%s", "CAN receive failed (bus unusable) during the CiA 402 power-up");
        return false;
      }
      Rx rx;
      dispatch(f, Ctx::PowerUp, rx);
      if (faulted_) return false;
      if (rx.kind != Rx::Kind::Tpdo) continue;
      NodeState& n = nodes_[rx.idx];
      got |= 1U << rx.idx;
      ++mstats_.tpdos_received;
      n.tpdo_seen = true;
      n.statusword = rx.pdo.word;
      n.actual_counts = rx.pdo.position_counts;
    }
    if (!check_heartbeats(Ctx::PowerUp)) return false;

    bool all_enabled = got == kAllNodes;
    for (std::size_t i = 0; i < kNodes; ++i) {
      if (decode_statusword(nodes_[i].statusword) != Cia402State::OperationEnabled) all_enabled = false;
    }
    for (std::size_t i = 0; i < kNodes; ++i) {
      NodeState& n = nodes_[i];
      const std::uint16_t cw = all_enabled ? kCwEnableOperation : power_up_controlword(n);
      n.target_counts = n.actual_counts;
      if (!send_or_fault(encode_rpdo1(node_id(i), cw, n.target_counts), "RPDO1")) return false;
      ++mstats_.rpdos_sent;
      n.cw_sent = cw;
    }
    if (all_enabled) {
      for (std::size_t i = 0; i < kNodes; ++i) target_rad_(static_cast<int>(i)) = counts_to_rad(i, nodes_[i].target_counts);
      return true;
    }
    if (clock_.now_ns() - start > cfg_.enable_timeout_ns) {
      for (std::size_t i = 0; i < kNodes; ++i) {
        const NodeState& n = nodes_[i];
        const Cia402State s = decode_statusword(n.statusword);
        if (n.tpdo_seen && s == Cia402State::OperationEnabled) continue;
        const auto un = static_cast<unsigned>(node_id(i));
        const double limit_s = static_cast<double>(cfg_.enable_timeout_ns) * 1e-9;
        if (!n.tpdo_seen) {
          latch(DriveFault::StartupFailed, node_id(i), "node %u: not operation enabled within %.2f s (no TPDO1 received)",
                un, limit_s);
        } else if (n.emcy_seen) {
          latch(DriveFault::StartupFailed, node_id(i),
                "node %u: not operation enabled within %.2f s (last state: %s, statusword 0x%04X, EMCY 0x%04X %s)", un,
                limit_s, to_string(s), static_cast<unsigned>(n.statusword), static_cast<unsigned>(n.last_emcy),
                emcy_text(n.last_emcy));
        } else {
          latch(DriveFault::StartupFailed, node_id(i),
                "node %u: not operation enabled within %.2f s (last state: %s, statusword 0x%04X)", un, limit_s,
                to_string(s), static_cast<unsigned>(n.statusword));
        }
        return false;
      }
    }
    t += period;
    if (!idle_until(t, Ctx::PowerUp)) return false;
  }
}

}  // namespace cms::hal::canopen
