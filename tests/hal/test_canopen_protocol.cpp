// Unit tests of the CANopen frame encoders/decoders, byte for byte against
// docs/can-protocol.md and CiA 301 expedited SDO.
#include "cms/hal/canopen/protocol.hpp"

#include <doctest/doctest.h>

#include <cstring>
#include <initializer_list>
#include <string>
#include <vector>

using namespace cms::hal;
using namespace cms::hal::canopen;

namespace {

//! The frame's bytes [0, len) as a vector, to compare with the document's layout.
std::vector<int> bytes(const CanFrame& f) {
  std::vector<int> v;
  for (std::size_t i = 0; i < f.len; ++i) v.push_back(f.data[i]);
  return v;
}

std::vector<int> B(std::initializer_list<int> l) { return std::vector<int>(l); }

//! Every frame the encoders produce is a plain data frame, and bytes beyond len are zero.
void check_clean(const CanFrame& f) {
  CHECK_FALSE(f.rtr);
  CHECK(f.error == kCanErrNone);
  for (std::size_t i = f.len; i < f.data.size(); ++i) CHECK(f.data[i] == 0);
}

CanFrame raw(std::uint32_t id, std::initializer_list<int> data) {
  CanFrame f;
  f.id = id;
  f.len = static_cast<std::uint8_t>(data.size());
  std::size_t i = 0;
  for (int b : data) f.data[i++] = static_cast<std::uint8_t>(b);
  return f;
}

}  // namespace

TEST_CASE("classify: COB-IDs of the frame table") {
  struct Row {
    std::uint32_t id;
    FrameKind kind;
    int node;
  };
  const Row rows[] = {
      {0x000, FrameKind::Nmt, 0},          {0x080, FrameKind::Sync, 0},
      {0x081, FrameKind::Emcy, 1},         {0x0FF, FrameKind::Emcy, 127},
      {0x183, FrameKind::Tpdo1, 3},        {0x206, FrameKind::Rpdo1, 6},
      {0x585, FrameKind::SdoResponse, 5},  {0x602, FrameKind::SdoRequest, 2},
      {0x701, FrameKind::Heartbeat, 1},    {0x77F, FrameKind::Heartbeat, 127},
      {0x180, FrameKind::Unknown, 0},      {0x200, FrameKind::Unknown, 0},
      {0x280, FrameKind::Unknown, 0},      {0x281, FrameKind::Unknown, 0},  // TPDO2: not in the protocol
      {0x700, FrameKind::Unknown, 0},      {0x7E5, FrameKind::Unknown, 0},  // LSS
      {0x800, FrameKind::Unknown, 0},      {0x123, FrameKind::Unknown, 0},
  };
  for (const Row& r : rows) {
    CAPTURE(r.id);
    const Classified c = classify(r.id);
    CHECK(c.kind == r.kind);
    CHECK(c.node == r.node);
  }
}

TEST_CASE("NMT: [command][node], COB-ID 0x000, 2 bytes") {
  const CanFrame s = encode_nmt(NmtCommand::Start, 0);
  CHECK(s.id == 0x000);
  CHECK(bytes(s) == B({0x01, 0x00}));
  check_clean(s);
  CHECK(bytes(encode_nmt(NmtCommand::Stop, 0)) == B({0x02, 0x00}));
  CHECK(bytes(encode_nmt(NmtCommand::PreOperational, 0)) == B({0x80, 0x00}));
  CHECK(bytes(encode_nmt(NmtCommand::ResetNode, 4)) == B({0x81, 0x04}));
  CHECK(bytes(encode_nmt(NmtCommand::ResetCommunication, 127)) == B({0x82, 0x7F}));

  NmtFrame n;
  REQUIRE(decode_nmt(encode_nmt(NmtCommand::PreOperational, 3), n));
  CHECK(n.command == NmtCommand::PreOperational);
  CHECK(n.node == 3);
  NmtFrame untouched{NmtCommand::Stop, 9};
  CHECK_FALSE(decode_nmt(raw(0x000, {0x01}), untouched));              // short
  CHECK_FALSE(decode_nmt(raw(0x000, {0x01, 0x00, 0x00}), untouched));  // long
  CHECK_FALSE(decode_nmt(raw(0x000, {0x03, 0x00}), untouched));        // no such command
  CHECK_FALSE(decode_nmt(raw(0x000, {0x01, 0x80}), untouched));        // node 128
  CHECK_FALSE(decode_nmt(raw(0x001, {0x01, 0x00}), untouched));        // wrong ID
  CHECK(untouched.command == NmtCommand::Stop);
  CHECK(untouched.node == 9);
}

TEST_CASE("SYNC: COB-ID 0x080, no data") {
  const CanFrame s = encode_sync();
  CHECK(s.id == 0x080);
  CHECK(s.len == 0);
  check_clean(s);
  CHECK(is_sync(s));
  CHECK_FALSE(is_sync(raw(0x080, {0x01})));  // SYNC with counter: not this protocol
  CHECK_FALSE(is_sync(raw(0x081, {})));
  CanFrame r = s;
  r.rtr = true;
  CHECK_FALSE(is_sync(r));
  CanFrame e = s;
  e.error = kCanErrBusOff;
  CHECK_FALSE(is_sync(e));
}

TEST_CASE("heartbeat: 0x700+n, one byte of NMT state") {
  const CanFrame c = encode_heartbeat(kControllerNodeId, NmtState::Operational);
  CHECK(c.id == 0x77F);
  CHECK(bytes(c) == B({0x05}));
  check_clean(c);
  CHECK(bytes(encode_heartbeat(1, NmtState::BootUp)) == B({0x00}));
  CHECK(bytes(encode_heartbeat(2, NmtState::Stopped)) == B({0x04}));
  CHECK(bytes(encode_heartbeat(3, NmtState::PreOperational)) == B({0x7F}));
  CHECK(encode_heartbeat(3, NmtState::PreOperational).id == 0x703);

  for (NmtState s : {NmtState::BootUp, NmtState::Stopped, NmtState::Operational, NmtState::PreOperational}) {
    Heartbeat h;
    REQUIRE(decode_heartbeat(encode_heartbeat(6, s), h));
    CHECK(h.node == 6);
    CHECK(h.state == s);
  }
  Heartbeat h{9, NmtState::Stopped};
  CHECK_FALSE(decode_heartbeat(raw(0x705, {0x01}), h));        // undefined state
  CHECK_FALSE(decode_heartbeat(raw(0x705, {0x05, 0x00}), h));  // 2 bytes
  CHECK_FALSE(decode_heartbeat(raw(0x705, {}), h));
  CHECK_FALSE(decode_heartbeat(raw(0x700, {0x05}), h));        // node 0
  CHECK_FALSE(decode_heartbeat(raw(0x185, {0x05}), h));
  CHECK(h.node == 9);
}

TEST_CASE("RPDO1/TPDO1: [word u16][position i32], little endian, 6 bytes") {
  const CanFrame r = encode_rpdo1(2, 0x000F, 0x12345678);
  CHECK(r.id == 0x202);
  CHECK(bytes(r) == B({0x0F, 0x00, 0x78, 0x56, 0x34, 0x12}));
  check_clean(r);
  // Negative counts: two's complement.
  CHECK(bytes(encode_rpdo1(1, 0x0006, -2)) == B({0x06, 0x00, 0xFE, 0xFF, 0xFF, 0xFF}));
  const CanFrame t = encode_tpdo1(5, 0x0637, -1'000'000);  // -1e6 = 0xFFF0BDC0
  CHECK(t.id == 0x185);
  CHECK(bytes(t) == B({0x37, 0x06, 0xC0, 0xBD, 0xF0, 0xFF}));
  check_clean(t);

  for (std::int32_t v : {0, 1, -1, 2147483647, -2147483647 - 1, 1'570'796, -42}) {
    Pdo1 p;
    REQUIRE(decode_tpdo1(encode_tpdo1(4, 0xBEEF, v), p));
    CHECK(p.node == 4);
    CHECK(p.word == 0xBEEF);
    CHECK(p.position_counts == v);
    REQUIRE(decode_rpdo1(encode_rpdo1(6, 0x0080, v), p));
    CHECK(p.node == 6);
    CHECK(p.word == 0x0080);
    CHECK(p.position_counts == v);
  }
  Pdo1 p{7, 7, 7};
  CHECK_FALSE(decode_tpdo1(encode_rpdo1(4, 0x000F, 1), p));   // an RPDO is not a TPDO
  CHECK_FALSE(decode_rpdo1(encode_tpdo1(4, 0x0027, 1), p));
  CHECK_FALSE(decode_tpdo1(raw(0x184, {0x27, 0, 1, 0, 0}), p));        // 5 bytes
  CHECK_FALSE(decode_tpdo1(raw(0x184, {0x27, 0, 1, 0, 0, 0, 0}), p));  // 7 bytes
  CHECK_FALSE(decode_tpdo1(raw(0x180, {0x27, 0, 1, 0, 0, 0}), p));     // node 0
  CanFrame e = encode_tpdo1(4, 0x0027, 1);
  e.error = kCanErrController;
  CHECK_FALSE(decode_tpdo1(e, p));
  CanFrame rtr = encode_tpdo1(4, 0x0027, 1);
  rtr.rtr = true;
  CHECK_FALSE(decode_tpdo1(rtr, p));
  CHECK(p.node == 7);
  CHECK(p.word == 7);
  CHECK(p.position_counts == 7);
}

TEST_CASE("EMCY: [error code u16][register u8][5 vendor bytes], 8 bytes") {
  const CanFrame f = encode_emcy(3, 0x8611, 0x01);
  CHECK(f.id == 0x083);
  CHECK(bytes(f) == B({0x11, 0x86, 0x01, 0, 0, 0, 0, 0}));
  check_clean(f);
  CHECK(bytes(encode_emcy(1, kEmcyNoError, 0x00)) == B({0, 0, 0, 0, 0, 0, 0, 0}));

  Emcy e;
  REQUIRE(decode_emcy(raw(0x086, {0x12, 0x86, 0x81, 1, 2, 3, 4, 5}), e));
  CHECK(e.node == 6);
  CHECK(e.error_code == 0x8612);
  CHECK(e.error_register == 0x81);
  CHECK(e.vendor == std::array<std::uint8_t, 5>{1, 2, 3, 4, 5});
  Emcy r;
  REQUIRE(decode_emcy(encode_emcy(2, kEmcyInjected, 0x80), r));
  CHECK(r.node == 2);
  CHECK(r.error_code == 0xFF00);
  CHECK(r.error_register == 0x80);

  Emcy u;
  u.node = 99;
  CHECK_FALSE(decode_emcy(raw(0x083, {0x11, 0x86, 0x01}), u));  // short EMCY: not this protocol
  CHECK_FALSE(decode_emcy(raw(0x080, {0, 0, 0, 0, 0, 0, 0, 0}), u));  // that is SYNC's ID
  CHECK_FALSE(decode_emcy(raw(0x103, {0, 0, 0, 0, 0, 0, 0, 0}), u));
  CHECK(u.node == 99);
}

TEST_CASE("EMCY codes of the simulator and their texts") {
  CHECK(kEmcyPositionLimit == 0x8612);
  CHECK(kEmcyVelocityLimit == 0x8611);
  CHECK(kEmcySyncWatchdog == 0x8250);
  CHECK(kEmcyInjected == 0xFF00);
  CHECK(std::string(emcy_text(0x0000)) == "error reset / no error");
  CHECK(std::string(emcy_text(0x1000)) == "generic error");
  CHECK(std::string(emcy_text(0x8611)) == "following error");
  CHECK(std::string(emcy_text(0x8612)) == "reference limit");
  CHECK(std::string(emcy_text(0x8130)) == "life guard or heartbeat error");
  CHECK(std::string(emcy_text(0x8250)) == "RPDO timeout (SYNC watchdog)");
  CHECK(std::string(emcy_text(0xFF00)) == "device specific (injected fault)");
  // Unlisted codes get their class.
  CHECK(std::string(emcy_text(0x2310)) == "current");
  CHECK(std::string(emcy_text(0x4210)) == "temperature");
  CHECK(std::string(emcy_text(0x8101)) == "communication");
  CHECK(std::string(emcy_text(0x8900)) == "monitoring");
  CHECK(std::string(emcy_text(0xFF42)) == "device specific");
  CHECK(std::string(emcy_text(0xB000)) == "unknown error code");
}

TEST_CASE("SDO download request: 0x2F/0x2B/0x27/0x23 for 1/2/3/4 bytes") {
  const CanFrame one = encode_sdo_download(2, 0x6060, 0x00, 8, 1);
  CHECK(one.id == 0x602);
  CHECK(bytes(one) == B({0x2F, 0x60, 0x60, 0x00, 0x08, 0x00, 0x00, 0x00}));
  check_clean(one);
  // 0x60C2:02 := -3 as one byte; the unused bytes stay zero.
  CHECK(bytes(encode_sdo_download(1, 0x60C2, 0x02, static_cast<std::uint8_t>(-3), 1)) ==
        B({0x2F, 0xC2, 0x60, 0x02, 0xFD, 0, 0, 0}));
  // A value wider than the size is cut to the size.
  CHECK(bytes(encode_sdo_download(1, 0x60C2, 0x02, 0xFFFFFFFDU, 1)) == B({0x2F, 0xC2, 0x60, 0x02, 0xFD, 0, 0, 0}));
  CHECK(bytes(encode_sdo_download(3, 0x1017, 0x00, 100, 2)) == B({0x2B, 0x17, 0x10, 0x00, 0x64, 0x00, 0, 0}));
  CHECK(bytes(encode_sdo_download(3, 0x2000, 0x05, 0x00ABCDEF, 3)) == B({0x27, 0x00, 0x20, 0x05, 0xEF, 0xCD, 0xAB, 0}));
  CHECK(bytes(encode_sdo_download(4, 0x607A, 0x00, 0x89ABCDEFU, 4)) ==
        B({0x23, 0x7A, 0x60, 0x00, 0xEF, 0xCD, 0xAB, 0x89}));

  for (int sz = 1; sz <= 4; ++sz) {
    const auto size = static_cast<std::uint8_t>(sz);
    SdoRequest r;
    const std::uint32_t v = 0xA1B2C3D4U;
    REQUIRE(decode_sdo_request(encode_sdo_download(5, 0x60C2, 0x01, v, size), r));
    CHECK(r.node == 5);
    CHECK(r.download);
    CHECK(r.index == 0x60C2);
    CHECK(r.sub == 0x01);
    CHECK(r.size_bytes == size);
    CHECK(r.value == (size == 4 ? v : v & ((1U << (8 * size)) - 1U)));
  }
  // Expedited, size not indicated (0x22): size 0, all four bytes.
  SdoRequest r;
  REQUIRE(decode_sdo_request(raw(0x601, {0x22, 0x64, 0x60, 0x00, 1, 2, 3, 4}), r));
  CHECK(r.download);
  CHECK(r.size_bytes == 0);
  CHECK(r.value == 0x04030201U);
}

TEST_CASE("SDO upload request: 0x40") {
  const CanFrame f = encode_sdo_upload(6, 0x6064, 0x00);
  CHECK(f.id == 0x606);
  CHECK(bytes(f) == B({0x40, 0x64, 0x60, 0x00, 0, 0, 0, 0}));
  check_clean(f);
  SdoRequest r;
  REQUIRE(decode_sdo_request(f, r));
  CHECK(r.node == 6);
  CHECK_FALSE(r.download);
  CHECK(r.index == 0x6064);
  CHECK(r.sub == 0);

  SdoRequest u;
  u.index = 0x1234;
  CHECK_FALSE(decode_sdo_request(raw(0x606, {0x40, 0x64, 0x60, 0x00, 0, 0, 0}), u));  // 7 bytes
  CHECK_FALSE(decode_sdo_request(raw(0x586, {0x40, 0x64, 0x60, 0x00, 0, 0, 0, 0}), u));  // a response ID
  CHECK_FALSE(decode_sdo_request(raw(0x606, {0x21, 0x64, 0x60, 0x00, 8, 0, 0, 0}), u));  // segmented download
  CHECK_FALSE(decode_sdo_request(raw(0x606, {0x60, 0x64, 0x60, 0x00, 0, 0, 0, 0}), u));  // segment upload (ccs 3)
  CHECK_FALSE(decode_sdo_request(raw(0x606, {0x80, 0x64, 0x60, 0x00, 0, 0, 0, 0}), u));  // client abort
  CHECK(u.index == 0x1234);
}

TEST_CASE("SDO responses: ack 0x60, upload reply 0x4F/0x4B/0x43/0x42, abort 0x80") {
  const CanFrame ack = encode_sdo_download_ack(2, 0x6060, 0x00);
  CHECK(ack.id == 0x582);
  CHECK(bytes(ack) == B({0x60, 0x60, 0x60, 0x00, 0, 0, 0, 0}));
  check_clean(ack);
  CHECK(bytes(encode_sdo_upload_reply(2, 0x6061, 0x00, 8, 1)) == B({0x4F, 0x61, 0x60, 0x00, 0x08, 0, 0, 0}));
  CHECK(bytes(encode_sdo_upload_reply(2, 0x6041, 0x00, 0x0637, 2)) == B({0x4B, 0x41, 0x60, 0x00, 0x37, 0x06, 0, 0}));
  CHECK(bytes(encode_sdo_upload_reply(2, 0x2000, 0x01, 0x030201, 3)) == B({0x47, 0x00, 0x20, 0x01, 1, 2, 3, 0}));
  CHECK(bytes(encode_sdo_upload_reply(2, 0x6064, 0x00, static_cast<std::uint32_t>(-1'000'000), 4)) ==
        B({0x43, 0x64, 0x60, 0x00, 0xC0, 0xBD, 0xF0, 0xFF}));
  CHECK(bytes(encode_sdo_upload_reply(2, 0x6064, 0x00, 0x01020304, 0)) == B({0x42, 0x64, 0x60, 0x00, 4, 3, 2, 1}));
  const CanFrame ab = encode_sdo_abort(2, 0x6060, 0x00, kSdoAbortNoObject);
  CHECK(ab.id == 0x582);
  CHECK(bytes(ab) == B({0x80, 0x60, 0x60, 0x00, 0x00, 0x00, 0x02, 0x06}));
  check_clean(ab);

  SdoResponse r;
  REQUIRE(decode_sdo_response(ack, r));
  CHECK(r.kind == SdoResponse::Kind::DownloadAck);
  CHECK(r.node == 2);
  CHECK(r.index == 0x6060);
  CHECK(r.sub == 0);
  REQUIRE(decode_sdo_response(ab, r));
  CHECK(r.kind == SdoResponse::Kind::Abort);
  CHECK(r.value == 0x06020000U);
  for (int sz = 0; sz <= 4; ++sz) {
    const auto size = static_cast<std::uint8_t>(sz);
    REQUIRE(decode_sdo_response(encode_sdo_upload_reply(4, 0x6064, 0x00, 0xFFF0BDC0U, size), r));
    CHECK(r.kind == SdoResponse::Kind::UploadReply);
    CHECK(r.node == 4);
    CHECK(r.index == 0x6064);
    CHECK(r.size_bytes == size);
    CHECK(r.value == (size == 0 || size == 4 ? 0xFFF0BDC0U : 0xFFF0BDC0U & ((1U << (8 * size)) - 1U)));
  }

  SdoResponse u;
  u.index = 0x4321;
  CHECK_FALSE(decode_sdo_response(raw(0x582, {0x60, 0x60, 0x60, 0x00}), u));              // 4 bytes
  CHECK_FALSE(decode_sdo_response(raw(0x602, {0x60, 0x60, 0x60, 0x00, 0, 0, 0, 0}), u));  // request ID
  CHECK_FALSE(decode_sdo_response(raw(0x582, {0x41, 0x64, 0x60, 0x00, 4, 0, 0, 0}), u));  // segmented upload
  CHECK_FALSE(decode_sdo_response(raw(0x582, {0x20, 0x64, 0x60, 0x00, 0, 0, 0, 0}), u));  // scs 1: segment ack
  CHECK_FALSE(decode_sdo_response(raw(0x580, {0x60, 0x60, 0x60, 0x00, 0, 0, 0, 0}), u));  // node 0
  CHECK(u.index == 0x4321);
}

TEST_CASE("SDO abort texts (CiA 301)") {
  CHECK(std::string(sdo_abort_text(0x06020000)) == "object does not exist in the object dictionary");
  CHECK(std::string(sdo_abort_text(kSdoAbortTimeout)) == "SDO protocol timed out");
  CHECK(std::string(sdo_abort_text(kSdoAbortNoSubindex)) == "sub-index does not exist");
  CHECK(std::string(sdo_abort_text(kSdoAbortReadOnly)) == "attempt to write a read only object");
  CHECK(std::string(sdo_abort_text(kSdoAbortValueRange)) == "invalid value for parameter");
  CHECK(std::string(sdo_abort_text(kSdoAbortGeneral)) == "general error");
  CHECK(std::string(sdo_abort_text(0x12345678)) == "unknown abort code");
}
