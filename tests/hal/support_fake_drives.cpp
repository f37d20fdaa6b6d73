// Six scripted CiA 402 drives for CanDrive's unit tests (see support_fake_drives.hpp):
// the drive side of docs/can-protocol.md, zero structural delay.
#include "support_fake_drives.hpp"

namespace cms::test {

using namespace hal::canopen;
using hal::CanFrame;

FakeDrives::FakeDrives(hal::LoopbackMedium& medium, std::size_t port, std::uint8_t node_base,
                       const FakeDriveScript& script)
    : port_(medium.port(port)), base_(node_base), script_(script) {
  for (std::size_t j = 0; j < nodes_.size(); ++j) nodes_[j].pos = script_.start_counts[j];
  medium.add_service(&FakeDrives::service_fn, this);
}

void FakeDrives::send_emcy(std::size_t j, std::uint16_t code, std::uint8_t reg) { send(encode_emcy(node(j), code, reg)); }

void FakeDrives::service(std::int64_t now) {
  for (std::size_t j = 0; j < nodes_.size(); ++j) {
    Node& n = nodes_[j];
    if (n.booted || now < script_.boot_at_ns || ((script_.never_boot >> j) & 1U) != 0) continue;
    n.booted = true;
    n.nmt = NmtState::PreOperational;  // CiA 301: after boot-up
    n.machine.boot();
    if (((script_.start_in_fault >> j) & 1U) != 0) n.machine.raise_fault();
    send(encode_heartbeat(node(j), NmtState::BootUp));
  }
  CanFrame f;
  while (port_.receive(f, now) == hal::IoResult::Ok) on_frame(f, now);
  for (std::size_t k = 0; k < n_timed_;) {
    if (timed_[k].due_ns <= now) {
      send(timed_[k].frame);
      timed_[k] = timed_[--n_timed_];
    } else {
      ++k;
    }
  }
  for (std::size_t j = 0; j < nodes_.size(); ++j) {
    Node& n = nodes_[j];
    if (!n.booted || n.hb_ms == 0 || n.hb_stopped || now < n.next_hb_ns) continue;
    send(encode_heartbeat(node(j), n.hb_override ? n.hb_state : n.nmt));
    const std::int64_t period = static_cast<std::int64_t>(n.hb_ms) * 1'000'000;
    while (n.next_hb_ns <= now) n.next_hb_ns += period;
  }
}

void FakeDrives::on_frame(const CanFrame& f, std::int64_t now) {
  if (hal::is_error(f)) return;
  NmtFrame nmt;
  if (decode_nmt(f, nmt)) {
    for (std::size_t j = 0; j < nodes_.size(); ++j) {
      Node& n = nodes_[j];
      if (!n.booted || (nmt.node != 0 && nmt.node != node(j))) continue;
      if (nmt.command == NmtCommand::Start) n.nmt = NmtState::Operational;
      if (nmt.command == NmtCommand::Stop) n.nmt = NmtState::Stopped;
      if (nmt.command == NmtCommand::PreOperational) n.nmt = NmtState::PreOperational;
    }
    return;
  }
  if (is_sync(f)) {
    on_sync(now);
    return;
  }
  const Classified c = classify(f.id);
  if (c.node < base_ || c.node >= base_ + nodes_.size()) return;
  const std::size_t j = c.node - base_;
  Node& n = nodes_[j];
  if (!n.booted) return;
  Pdo1 p;
  if (decode_rpdo1(f, p) && n.nmt == NmtState::Operational) {
    n.rpdo_pending = true;
    n.cw = p.word;
    n.target = p.position_counts;
    return;
  }
  SdoRequest r;
  if (decode_sdo_request(f, r) && n.nmt != NmtState::Stopped) on_sdo(j, r, now);
}

void FakeDrives::on_sync(std::int64_t now) {
  ++syncs_;
  for (std::size_t j = 0; j < nodes_.size(); ++j) {
    Node& n = nodes_[j];
    if (!n.booted || n.nmt != NmtState::Operational) continue;
    // Protocol, "What the simulated drive does": sample and report, then latch.
    const CanFrame t = encode_tpdo1(node(j), n.machine.statusword(), n.pos);
    if (n.drop > 0) {
      --n.drop;
    } else if (n.delay_n > 0 && n_timed_ < timed_.size()) {
      --n.delay_n;
      timed_[n_timed_++] = Timed{now + n.delay_ns, t};
    } else {
      send(t);
    }
    if (!n.rpdo_pending) continue;
    n.rpdo_pending = false;
    const bool was_fault = n.machine.state() == Cia402State::Fault;
    n.machine.on_controlword(n.cw);
    if (was_fault && ((script_.sticky_fault >> j) & 1U) != 0) n.machine.raise_fault();
    if (n.machine.operation_enabled()) n.pos = n.target;  // zero structural delay
  }
}

void FakeDrives::on_sdo(std::size_t j, const SdoRequest& r, std::int64_t now) {
  Node& n = nodes_[j];
  const std::uint8_t id = node(j);
  if (static_cast<int>(j) == script_.silent_sdo_joint && r.index == script_.silent_sdo_index) return;
  if (static_cast<int>(j) == script_.abort_joint && r.index == script_.abort_index && r.sub == script_.abort_sub) {
    send(encode_sdo_abort(id, r.index, r.sub, script_.abort_code));
    return;
  }
  const auto abort = [&](std::uint32_t code) { send(encode_sdo_abort(id, r.index, r.sub, code)); };
  const auto ack = [&]() { send(encode_sdo_download_ack(id, r.index, r.sub)); };
  const auto reply = [&](std::uint32_t v, std::uint8_t size) { send(encode_sdo_upload_reply(id, r.index, r.sub, v, size)); };
  const auto size_ok = [&](std::uint8_t want) {
    if (r.size_bytes == want || r.size_bytes == 0) return true;
    abort(0x06070010);  // length of service parameter does not match
    return false;
  };
  switch (r.index) {
    case kObjModesOfOperation:
      if (r.sub != 0) return abort(kSdoAbortNoSubindex);
      if (!r.download) return reply(static_cast<std::uint8_t>(n.mode), 1);
      if (!size_ok(1)) return;
      n.mode = static_cast<std::int8_t>(r.value & 0xFFU);
      return ack();
    case kObjModesOfOperationDisplay:
      if (r.sub != 0) return abort(kSdoAbortNoSubindex);
      if (r.download) return abort(kSdoAbortReadOnly);
      if (static_cast<int>(j) == script_.mode_display_joint) {
        return reply(static_cast<std::uint8_t>(script_.mode_display_value), 1);
      }
      return reply(static_cast<std::uint8_t>(n.mode), 1);
    case kObjInterpolationPeriod:
      if (r.sub == 0) return r.download ? abort(kSdoAbortReadOnly) : reply(2, 1);
      if (r.sub > 2) return abort(kSdoAbortNoSubindex);
      if (!r.download) return reply(r.sub == 1 ? n.ip_mantissa : static_cast<std::uint8_t>(n.ip_exponent), 1);
      if (!size_ok(1)) return;
      if (r.sub == 1) n.ip_mantissa = static_cast<std::uint8_t>(r.value);
      else n.ip_exponent = static_cast<std::int8_t>(r.value & 0xFFU);
      return ack();
    case kObjHeartbeatTime:
      if (r.sub != 0) return abort(kSdoAbortNoSubindex);
      if (!r.download) return reply(n.hb_ms, 2);
      if (!size_ok(2)) return;
      n.hb_ms = static_cast<std::uint16_t>(r.value);
      n.next_hb_ns = now + static_cast<std::int64_t>(n.hb_ms) * 1'000'000;
      return ack();
    case kObjPositionActual:
      if (r.sub != 0) return abort(kSdoAbortNoSubindex);
      if (r.download) return abort(kSdoAbortReadOnly);
      return reply(static_cast<std::uint32_t>(n.pos), 4);
    case kObjStatusword:
      if (r.download) return abort(kSdoAbortReadOnly);
      return reply(n.machine.statusword(), 2);
    default:
      return abort(kSdoAbortNoObject);
  }
}

}  // namespace cms::test
