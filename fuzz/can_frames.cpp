// Fuzz target: every CAN frame decoder of the master (TPDO1, EMCY, heartbeat, SDO response,
// NMT/SYNC, SocketCAN error frames) on arbitrary frames, with encode/decode round trips.
#include "fuzz_support.hpp"

#include "cms/hal/can/socketcan_bus.hpp"
#include "cms/hal/canopen/protocol.hpp"

#include <cstring>

using namespace cms::hal;
using namespace cms::hal::canopen;

namespace {

constexpr std::uint32_t kLinuxErrFlag = 0x20000000U;  // CAN_ERR_FLAG of <linux/can.h>
constexpr std::uint32_t kAllErrorBits = 0x1FFU;       // the CanErrorBits defined

bool nonempty(const char* s) { return s != nullptr && s[0] != '\0'; }

bool same(const SdoResponse& a, const SdoResponse& b) {
  return a.kind == b.kind && a.node == b.node && a.index == b.index && a.sub == b.sub && a.value == b.value &&
         a.size_bytes == b.size_bytes;
}

void check_frame(const CanFrame& f) {
  const Classified c = classify(f.id);
  CMS_FUZZ_CHECK(c.node <= 0x7F, "a node-ID is 7 bits");
  CMS_FUZZ_CHECK((c.node == 0) == (c.kind == FrameKind::Unknown || c.kind == FrameKind::Nmt || c.kind == FrameKind::Sync),
                 "node-specific kinds carry a node, the others none");
  const bool data_frame = !is_error(f) && !f.rtr;

  Pdo1 p;
  if (decode_tpdo1(f, p)) {
    CMS_FUZZ_CHECK(data_frame && f.len == 6 && c.kind == FrameKind::Tpdo1 && c.node == p.node && p.node >= 1,
                   "TPDO1 accepted only as a 6-byte data frame on 0x180+n");
    const CanFrame g = encode_tpdo1(p.node, p.word, p.position_counts);
    CMS_FUZZ_CHECK(g.id == f.id && g.len == f.len && std::memcmp(g.data.data(), f.data.data(), 6) == 0,
                   "TPDO1 decode -> encode reproduces the frame");
  }
  Pdo1 rp;
  if (decode_rpdo1(f, rp)) {
    CMS_FUZZ_CHECK(data_frame && f.len == 6 && c.kind == FrameKind::Rpdo1 && c.node == rp.node, "RPDO1 layout");
  }
  Emcy e;
  if (decode_emcy(f, e)) {
    CMS_FUZZ_CHECK(data_frame && f.len == 8 && c.kind == FrameKind::Emcy && c.node == e.node && e.node >= 1,
                   "EMCY accepted only as an 8-byte data frame on 0x80+n");
    const CanFrame g = encode_emcy(e.node, e.error_code, e.error_register);
    CMS_FUZZ_CHECK(g.id == f.id && g.len == f.len && std::memcmp(g.data.data(), f.data.data(), 3) == 0 &&
                       std::memcmp(e.vendor.data(), f.data.data() + 3, 5) == 0,
                   "EMCY decode -> encode reproduces the frame");
    CMS_FUZZ_CHECK(nonempty(emcy_text(e.error_code)), "every EMCY code has a text");
  }
  Heartbeat h;
  if (decode_heartbeat(f, h)) {
    CMS_FUZZ_CHECK(data_frame && f.len == 1 && c.kind == FrameKind::Heartbeat && c.node == h.node && h.node >= 1,
                   "heartbeat accepted only as a 1-byte data frame on 0x700+n");
    CMS_FUZZ_CHECK(h.state == NmtState::BootUp || h.state == NmtState::Stopped || h.state == NmtState::Operational ||
                       h.state == NmtState::PreOperational,
                   "a heartbeat carries a defined NMT state");
    const CanFrame g = encode_heartbeat(h.node, h.state);
    CMS_FUZZ_CHECK(g.id == f.id && g.len == 1 && g.data[0] == f.data[0], "heartbeat round trip");
  }
  SdoResponse s;
  if (decode_sdo_response(f, s)) {
    CMS_FUZZ_CHECK(data_frame && f.len == 8 && c.kind == FrameKind::SdoResponse && c.node == s.node && s.node >= 1,
                   "SDO response accepted only as an 8-byte data frame on 0x580+n");
    CMS_FUZZ_CHECK(s.size_bytes <= 4, "expedited size is 0..4");
    if (s.kind == SdoResponse::Kind::UploadReply && s.size_bytes > 0 && s.size_bytes < 4) {
      CMS_FUZZ_CHECK((s.value >> (8U * s.size_bytes)) == 0U, "an upload value fits its indicated size");
    }
    CanFrame g;
    switch (s.kind) {
      case SdoResponse::Kind::DownloadAck: g = encode_sdo_download_ack(s.node, s.index, s.sub); break;
      case SdoResponse::Kind::UploadReply: g = encode_sdo_upload_reply(s.node, s.index, s.sub, s.value, s.size_bytes); break;
      case SdoResponse::Kind::Abort:
        g = encode_sdo_abort(s.node, s.index, s.sub, s.value);
        CMS_FUZZ_CHECK(nonempty(sdo_abort_text(s.value)), "every abort code has a text");
        break;
    }
    SdoResponse s2;
    CMS_FUZZ_CHECK(decode_sdo_response(g, s2) && same(s, s2), "SDO response decode -> encode -> decode is stable");
  }
  NmtFrame n;
  if (decode_nmt(f, n)) CMS_FUZZ_CHECK(data_frame && f.id == kCobNmt && f.len == 2 && n.node <= 0x7F, "NMT layout");
  if (is_sync(f)) CMS_FUZZ_CHECK(data_frame && f.id == kCobSync && f.len == 0, "SYNC layout");
  SdoRequest q;
  if (decode_sdo_request(f, q)) CMS_FUZZ_CHECK(data_frame && c.kind == FrameKind::SdoRequest && q.size_bytes <= 4, "SDO request layout");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  cms::fuzz::Bytes b(data, size);
  const std::uint8_t mode = b.byte();

  // 1. An arbitrary frame through every decoder.
  CanFrame f;
  f.id = (mode & 1U) != 0U ? b.take<std::uint32_t>() : (b.take<std::uint16_t>() & 0x7FFU);
  f.len = static_cast<std::uint8_t>((mode & 2U) != 0U ? b.byte() : b.byte() % 9U);
  f.rtr = (mode & 4U) != 0U;
  f.error = (mode & 8U) != 0U ? b.take<std::uint32_t>() : 0U;
  for (auto& d : f.data) d = b.byte();
  check_frame(f);

  // 2. Frames made by the encoders from arbitrary fields decode back to the fields.
  const auto node = static_cast<std::uint8_t>(1U + b.byte() % 127U);
  const auto w16 = b.take<std::uint16_t>();
  const auto v32 = b.take<std::uint32_t>();
  const auto sub = b.byte();
  Pdo1 p;
  CMS_FUZZ_CHECK(decode_tpdo1(encode_tpdo1(node, w16, static_cast<std::int32_t>(v32)), p) && p.node == node &&
                     p.word == w16 && p.position_counts == static_cast<std::int32_t>(v32),
                 "TPDO1 encode -> decode round trip");
  Emcy e;
  CMS_FUZZ_CHECK(decode_emcy(encode_emcy(node, w16, sub), e) && e.node == node && e.error_code == w16 &&
                     e.error_register == sub,
                 "EMCY encode -> decode round trip");
  const NmtState states[] = {NmtState::BootUp, NmtState::Stopped, NmtState::Operational, NmtState::PreOperational};
  const NmtState st = states[sub % 4U];
  Heartbeat h;
  CMS_FUZZ_CHECK(decode_heartbeat(encode_heartbeat(node, st), h) && h.node == node && h.state == st,
                 "heartbeat encode -> decode round trip");
  const auto size_bytes = static_cast<std::uint8_t>(sub % 6U);  // 0 and 5: "size not indicated"
  SdoResponse s;
  CMS_FUZZ_CHECK(decode_sdo_response(encode_sdo_upload_reply(node, w16, sub, v32, size_bytes), s) &&
                     s.kind == SdoResponse::Kind::UploadReply && s.node == node && s.index == w16 && s.sub == sub,
                 "SDO upload reply encode -> decode round trip");
  if (size_bytes >= 1 && size_bytes <= 4) {
    const std::uint32_t mask = size_bytes == 4 ? 0xFFFFFFFFU : ((1U << (8U * size_bytes)) - 1U);
    CMS_FUZZ_CHECK(s.size_bytes == size_bytes && s.value == (v32 & mask), "SDO upload value round trip");
  } else {
    CMS_FUZZ_CHECK(s.size_bytes == 0 && s.value == v32, "SDO upload without size round trip");
  }
  CMS_FUZZ_CHECK(decode_sdo_response(encode_sdo_abort(node, w16, sub, v32), s) && s.kind == SdoResponse::Kind::Abort &&
                     s.value == v32 && s.index == w16,
                 "SDO abort round trip");
  CMS_FUZZ_CHECK(decode_sdo_response(encode_sdo_download_ack(node, w16, sub), s) &&
                     s.kind == SdoResponse::Kind::DownloadAck && s.index == w16 && s.sub == sub,
                 "SDO download ack round trip");

  // 3. The SocketCAN error-frame decoder on an arbitrary can_id and payload (len may lie).
  const std::uint32_t can_id = (mode & 0x10U) != 0U ? (f.id | kLinuxErrFlag) : f.id;
  const std::size_t len = (mode & 0x20U) != 0U ? f.len : (f.len % 9U);
  const std::uint32_t bits = decode_error_frame(can_id, (mode & 0x40U) != 0U ? nullptr : f.data.data(),
                                                (mode & 0x40U) != 0U ? 0 : (len > 8 ? 8 : len));
  CMS_FUZZ_CHECK((bits & ~kAllErrorBits) == 0U, "error bits are CanErrorBits only");
  if ((can_id & kLinuxErrFlag) == 0U) CMS_FUZZ_CHECK(bits == kCanErrNone, "a data frame is no error report");
  CMS_FUZZ_CHECK((bits & ~can_id) == 0U, "an error class is reported only if the frame has it");
  return 0;
}
