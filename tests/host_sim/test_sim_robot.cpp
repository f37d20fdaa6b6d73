// SimRobot against the protocol document, byte for byte on a loopback bus: boot-up and
// heartbeats, NMT, the SDO server, CiA 402 over RPDO1, SYNC -> TPDO1, protection, watchdog.
#include "rig.hpp"

#include "cms/hal/sim_drive.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <string>
#include <vector>

using namespace host_sim_test;
using cms::core::deg2rad;

namespace {

std::vector<int> le32(std::int32_t v) {
  const auto u = static_cast<std::uint32_t>(v);
  return {static_cast<int>(u & 0xFF), static_cast<int>((u >> 8) & 0xFF), static_cast<int>((u >> 16) & 0xFF),
          static_cast<int>(u >> 24)};
}

std::string tpdo_hex(std::uint8_t node, std::uint16_t sw, std::int32_t pos) {
  const auto p = le32(pos);
  return hex(0x180U + node, {sw & 0xFF, sw >> 8, p[0], p[1], p[2], p[3]});
}

//! Times (ms) at which the robot sent frames with this COB-ID since `from`.
std::vector<double> times_ms(const Rig& rig, std::uint32_t id, std::size_t from = 0) {
  std::vector<double> t;
  for (const auto& s : rig.from_robot(from)) {
    if (s.frame.id == id) t.push_back(static_cast<double>(s.t_ns) / 1e6);
  }
  return t;
}

}  // namespace

TEST_CASE("power-on: six boot-up frames, then heartbeats every 100 ms until 0x1017 changes it") {
  Rig rig(paper_config());
  const auto boot = rig.robot_hex(0);
  REQUIRE(boot.size() == 6);
  for (int j = 0; j < 6; ++j) CHECK(boot[static_cast<std::size_t>(j)] == hex(0x701U + static_cast<unsigned>(j), {0x00}));
  for (const auto& s : rig.from_robot(0)) CHECK(s.t_ns == 0);

  rig.advance_to(350 * kMs);
  CHECK(times_ms(rig, 0x703) == std::vector<double>{0.0, 100.0, 200.0, 300.0});
  for (const auto& s : rig.from_robot(6)) CHECK(hex(s.frame).substr(4) == "7F");  // pre-operational

  // 0x1017 := 50 ms on node 3 restarts its producer from the write.
  CHECK(rig.ask(raw(0x603, {0x2B, 0x17, 0x10, 0x00, 50, 0, 0, 0})) == hex(0x583, {0x60, 0x17, 0x10, 0, 0, 0, 0, 0}));
  std::size_t m = rig.mark();
  rig.advance_to(520 * kMs);
  CHECK(times_ms(rig, 0x703, m) == std::vector<double>{400.0, 450.0, 500.0});
  CHECK(times_ms(rig, 0x701, m) == std::vector<double>{400.0, 500.0});

  // 0 switches the producer off (CiA 301).
  rig.ask(raw(0x603, {0x2B, 0x17, 0x10, 0x00, 0, 0, 0, 0}));
  m = rig.mark();
  rig.advance(1000 * kMs);
  CHECK(times_ms(rig, 0x703, m).empty());
  CHECK(times_ms(rig, 0x702, m).size() == 10);
  CHECK(rig.robot.stats().boot_ups == 6);
}

TEST_CASE("heartbeats after a late service: one frame, then the period from there (no burst)") {
  Rig rig(paper_config());
  const std::size_t m = rig.mark();
  rig.clock.advance(350 * kMs);  // the process was not scheduled for 350 ms
  rig.medium.service();
  CHECK(times_ms(rig, 0x701, m) == std::vector<double>{350.0});
  rig.advance(200 * kMs);
  CHECK(times_ms(rig, 0x701, m) == std::vector<double>{350.0, 450.0, 550.0});
}

TEST_CASE("SDO server: every object of the protocol, byte for byte, and the CiA 301 abort codes") {
  Rig rig(paper_config());
  const auto p2 = le32(-1570796);  // node 2 = A2 at -90 deg, 1e6 counts/rad
  struct Case {
    const char* what;
    hal::CanFrame request;
    std::string response;
  };
  const Case cases[] = {
      {"read 0x6061 before CSP", raw(0x602, {0x40, 0x61, 0x60, 0, 0, 0, 0, 0}), hex(0x582, {0x4F, 0x61, 0x60, 0, 0, 0, 0, 0})},
      {"write 0x6060 := 8", raw(0x602, {0x2F, 0x60, 0x60, 0, 8, 0, 0, 0}), hex(0x582, {0x60, 0x60, 0x60, 0, 0, 0, 0, 0})},
      {"read 0x6061 = 8", raw(0x602, {0x40, 0x61, 0x60, 0, 0, 0, 0, 0}), hex(0x582, {0x4F, 0x61, 0x60, 0, 8, 0, 0, 0})},
      {"read 0x6060 = 8", raw(0x602, {0x40, 0x60, 0x60, 0, 0, 0, 0, 0}), hex(0x582, {0x4F, 0x60, 0x60, 0, 8, 0, 0, 0})},
      {"write 0x60C2:1 := 12", raw(0x602, {0x2F, 0xC2, 0x60, 1, 12, 0, 0, 0}), hex(0x582, {0x60, 0xC2, 0x60, 1, 0, 0, 0, 0})},
      {"write 0x60C2:2 := -3", raw(0x602, {0x2F, 0xC2, 0x60, 2, 0xFD, 0, 0, 0}), hex(0x582, {0x60, 0xC2, 0x60, 2, 0, 0, 0, 0})},
      {"read 0x60C2:0", raw(0x602, {0x40, 0xC2, 0x60, 0, 0, 0, 0, 0}), hex(0x582, {0x4F, 0xC2, 0x60, 0, 2, 0, 0, 0})},
      {"read 0x60C2:1", raw(0x602, {0x40, 0xC2, 0x60, 1, 0, 0, 0, 0}), hex(0x582, {0x4F, 0xC2, 0x60, 1, 12, 0, 0, 0})},
      {"read 0x60C2:2", raw(0x602, {0x40, 0xC2, 0x60, 2, 0, 0, 0, 0}), hex(0x582, {0x4F, 0xC2, 0x60, 2, 0xFD, 0, 0, 0})},
      {"write 0x1017 := 100", raw(0x602, {0x2B, 0x17, 0x10, 0, 100, 0, 0, 0}), hex(0x582, {0x60, 0x17, 0x10, 0, 0, 0, 0, 0})},
      {"read 0x1017", raw(0x602, {0x40, 0x17, 0x10, 0, 0, 0, 0, 0}), hex(0x582, {0x4B, 0x17, 0x10, 0, 100, 0, 0, 0})},
      {"read 0x6064", raw(0x602, {0x40, 0x64, 0x60, 0, 0, 0, 0, 0}), hex(0x582, {0x43, 0x64, 0x60, 0, p2[0], p2[1], p2[2], p2[3]})},
      {"read 0x6041", raw(0x602, {0x40, 0x41, 0x60, 0, 0, 0, 0, 0}), hex(0x582, {0x4B, 0x41, 0x60, 0, 0x40, 0, 0, 0})},
      {"read 0x6040", raw(0x602, {0x40, 0x40, 0x60, 0, 0, 0, 0, 0}), hex(0x582, {0x4B, 0x40, 0x60, 0, 0, 0, 0, 0})},
      {"read 0x607A", raw(0x602, {0x40, 0x7A, 0x60, 0, 0, 0, 0, 0}), hex(0x582, {0x43, 0x7A, 0x60, 0, 0, 0, 0, 0})},
      {"size not indicated", raw(0x602, {0x22, 0x17, 0x10, 0, 0x32, 0, 0, 0}), hex(0x582, {0x60, 0x17, 0x10, 0, 0, 0, 0, 0})},
      {"read it back", raw(0x602, {0x40, 0x17, 0x10, 0, 0, 0, 0, 0}), hex(0x582, {0x4B, 0x17, 0x10, 0, 0x32, 0, 0, 0})},
      // Aborts: [80][index][sub][code u32]
      {"unknown object", raw(0x602, {0x40, 0x00, 0x10, 0, 0, 0, 0, 0}), hex(0x582, {0x80, 0x00, 0x10, 0, 0x00, 0x00, 0x02, 0x06})},
      {"unknown object write", raw(0x602, {0x23, 0x7B, 0x60, 0, 1, 2, 3, 4}), hex(0x582, {0x80, 0x7B, 0x60, 0, 0x00, 0x00, 0x02, 0x06})},
      {"write read-only 0x6041", raw(0x602, {0x2B, 0x41, 0x60, 0, 6, 0, 0, 0}), hex(0x582, {0x80, 0x41, 0x60, 0, 0x02, 0x00, 0x01, 0x06})},
      {"write read-only 0x6061", raw(0x602, {0x2F, 0x61, 0x60, 0, 8, 0, 0, 0}), hex(0x582, {0x80, 0x61, 0x60, 0, 0x02, 0x00, 0x01, 0x06})},
      {"write read-only 0x6064", raw(0x602, {0x23, 0x64, 0x60, 0, 0, 0, 0, 0}), hex(0x582, {0x80, 0x64, 0x60, 0, 0x02, 0x00, 0x01, 0x06})},
      {"write read-only 0x60C2:0", raw(0x602, {0x2F, 0xC2, 0x60, 0, 2, 0, 0, 0}), hex(0x582, {0x80, 0xC2, 0x60, 0, 0x02, 0x00, 0x01, 0x06})},
      {"0x6060 with 2 bytes", raw(0x602, {0x2B, 0x60, 0x60, 0, 8, 0, 0, 0}), hex(0x582, {0x80, 0x60, 0x60, 0, 0x12, 0x00, 0x07, 0x06})},
      {"0x1017 with 1 byte", raw(0x602, {0x2F, 0x17, 0x10, 0, 100, 0, 0, 0}), hex(0x582, {0x80, 0x17, 0x10, 0, 0x13, 0x00, 0x07, 0x06})},
      {"0x1017 with 4 bytes", raw(0x602, {0x23, 0x17, 0x10, 0, 100, 0, 0, 0}), hex(0x582, {0x80, 0x17, 0x10, 0, 0x12, 0x00, 0x07, 0x06})},
      {"0x607A with 2 bytes", raw(0x602, {0x2B, 0x7A, 0x60, 0, 1, 0, 0, 0}), hex(0x582, {0x80, 0x7A, 0x60, 0, 0x13, 0x00, 0x07, 0x06})},
      {"no sub-index 0x60C2:3", raw(0x602, {0x40, 0xC2, 0x60, 3, 0, 0, 0, 0}), hex(0x582, {0x80, 0xC2, 0x60, 3, 0x11, 0x00, 0x09, 0x06})},
      {"no sub-index 0x6060:1", raw(0x602, {0x2F, 0x60, 0x60, 1, 8, 0, 0, 0}), hex(0x582, {0x80, 0x60, 0x60, 1, 0x11, 0x00, 0x09, 0x06})},
      {"mode 1 (profile position) not offered", raw(0x602, {0x2F, 0x60, 0x60, 0, 1, 0, 0, 0}), hex(0x582, {0x80, 0x60, 0x60, 0, 0x30, 0x00, 0x09, 0x06})},
      {"interpolation mantissa 0", raw(0x602, {0x2F, 0xC2, 0x60, 1, 0, 0, 0, 0}), hex(0x582, {0x80, 0xC2, 0x60, 1, 0x30, 0x00, 0x09, 0x06})},
      {"interpolation exponent -7", raw(0x602, {0x2F, 0xC2, 0x60, 2, 0xF9, 0, 0, 0}), hex(0x582, {0x80, 0xC2, 0x60, 2, 0x30, 0x00, 0x09, 0x06})},
      {"segmented download", raw(0x602, {0x21, 0x60, 0x60, 0, 4, 0, 0, 0}), hex(0x582, {0x80, 0x60, 0x60, 0, 0x01, 0x00, 0x04, 0x05})},
      {"block upload", raw(0x602, {0xA0, 0x64, 0x60, 0, 0, 0, 0, 0}), hex(0x582, {0x80, 0x64, 0x60, 0, 0x01, 0x00, 0x04, 0x05})},
  };
  for (const Case& c : cases) {
    CAPTURE(c.what);
    CHECK(rig.ask(c.request) == c.response);
  }
  CHECK(rig.robot.stats().sdo_aborts == 17);

  // A client's abort, a short frame and requests for other nodes get no answer.
  std::size_t m = rig.mark();
  rig.send(raw(0x602, {0x80, 0x60, 0x60, 0, 0, 0, 0, 0}));
  rig.send(raw(0x602, {0x40, 0x61, 0x60, 0}));
  rig.send(raw(0x607, {0x40, 0x61, 0x60, 0, 0, 0, 0, 0}));
  CHECK(rig.robot_hex(m).empty());
  CHECK(rig.robot.stats().malformed_frames == 1);

  // No SDO while stopped (CiA 301); answered again after pre-operational.
  rig.send(co::encode_nmt(co::NmtCommand::Stop, 2));
  m = rig.mark();
  rig.send(raw(0x602, {0x40, 0x61, 0x60, 0, 0, 0, 0, 0}));
  CHECK(rig.robot_hex(m).empty());
  rig.send(co::encode_nmt(co::NmtCommand::PreOperational, 2));
  CHECK(rig.ask(raw(0x602, {0x40, 0x61, 0x60, 0, 0, 0, 0, 0})) == hex(0x582, {0x4F, 0x61, 0x60, 0, 8, 0, 0, 0}));
}

TEST_CASE("NMT: operational, stopped, pre-operational, reset communication and reset node") {
  Rig rig(paper_config());
  rig.send(co::encode_nmt(co::NmtCommand::Start, 0));
  rig.send(co::encode_nmt(co::NmtCommand::Stop, 3));
  std::size_t m = rig.mark();
  rig.advance_to(100 * kMs);
  CHECK(rig.robot_hex(m) == std::vector<std::string>{hex(0x701, {0x05}), hex(0x702, {0x05}), hex(0x703, {0x04}),
                                                     hex(0x704, {0x05}), hex(0x705, {0x05}), hex(0x706, {0x05})});
  // No PDOs but in operational: node 3 (stopped) sends no TPDO at a SYNC.
  const auto tpdos = rig.sync_tpdos();
  REQUIRE(tpdos.size() == 5);
  for (const auto& p : tpdos) CHECK(p.node != 3);

  // An NMT command for a node that is not ours changes nothing.
  rig.send(co::encode_nmt(co::NmtCommand::Stop, 9));
  CHECK(rig.robot.node(0).nmt == co::NmtState::Operational);
  CHECK(rig.robot.stats().nmt_commands == 2);

  // Reset communication: boot-up at once, 0x1017 back to 100, application objects kept.
  rig.ask(raw(0x602, {0x2B, 0x17, 0x10, 0, 40, 0, 0, 0}));
  rig.ask(raw(0x602, {0x2F, 0x60, 0x60, 0, 8, 0, 0, 0}));
  m = rig.mark();
  rig.send(co::encode_nmt(co::NmtCommand::ResetCommunication, 2));
  CHECK(rig.robot_hex(m) == std::vector<std::string>{hex(0x702, {0x00})});
  CHECK(rig.robot.node(1).nmt == co::NmtState::PreOperational);
  CHECK(rig.ask(raw(0x602, {0x40, 0x17, 0x10, 0, 0, 0, 0, 0})) == hex(0x582, {0x4B, 0x17, 0x10, 0, 100, 0, 0, 0}));
  CHECK(rig.ask(raw(0x602, {0x40, 0x61, 0x60, 0, 0, 0, 0, 0})) == hex(0x582, {0x4F, 0x61, 0x60, 0, 8, 0, 0, 0}));

  // Reset node: the application starts over too (no mode, CiA 402 switch on disabled).
  m = rig.mark();
  rig.send(co::encode_nmt(co::NmtCommand::ResetNode, 2));
  CHECK(rig.robot_hex(m) == std::vector<std::string>{hex(0x702, {0x00})});
  CHECK(rig.ask(raw(0x602, {0x40, 0x61, 0x60, 0, 0, 0, 0, 0})) == hex(0x582, {0x4F, 0x61, 0x60, 0, 0, 0, 0, 0}));
  CHECK(rig.robot.node(1).state == co::Cia402State::SwitchOnDisabled);

  // Heartbeats restart from the boot-up: next one 100 ms after it.
  const std::int64_t booted = rig.now();
  m = rig.mark();
  rig.advance(100 * kMs);
  const auto t = times_ms(rig, 0x702, m);
  REQUIRE(!t.empty());
  CHECK(t.front() == doctest::Approx(static_cast<double>(booted) / 1e6 + 100.0));
}

TEST_CASE("CiA 402 power-up over RPDO1: statuswords in TPDO1, RPDO1 ignored outside operational") {
  Rig rig(paper_config());
  const std::int32_t a2 = -1570796;
  // Pre-operational: the RPDO is ignored (CiA 301), no TPDO at SYNC.
  rig.send(co::encode_rpdo1(2, co::kCwShutdown, a2));
  CHECK(rig.robot.stats().rpdos_ignored == 1);
  CHECK(rig.robot.node(1).state == co::Cia402State::SwitchOnDisabled);
  CHECK(rig.sync_tpdos().empty());

  rig.send(co::encode_nmt(co::NmtCommand::Start, 0));
  rig.ask(co::encode_sdo_download(2, co::kObjModesOfOperation, 0, 8, 1));
  const std::size_t m0 = rig.mark();
  rig.advance(12 * kMs);
  rig.sync();
  // Six TPDO1 right after the SYNC (same time stamp), in node order.
  const auto all = rig.from_robot(m0);
  std::vector<std::string> tp;
  for (const auto& s : all) {
    if ((s.frame.id & 0x780U) == 0x180U) {
      tp.push_back(hex(s.frame));
      CHECK(s.t_ns == rig.now());
    }
  }
  REQUIRE(tp.size() == 6);
  CHECK(tp[0] == tpdo_hex(1, 0x0040, 0));
  CHECK(tp[1] == tpdo_hex(2, 0x0040, a2));
  CHECK(tp[2] == tpdo_hex(3, 0x0040, 1221730));
  CHECK(tp[4] == tpdo_hex(5, 0x0040, 349066));

  struct Step {
    std::uint16_t cw;
    std::uint16_t sw;
  };
  for (const Step s : {Step{0x0006, 0x0021}, Step{0x0007, 0x0033}, Step{0x000F, 0x0037}, Step{0x0007, 0x0033},
                       Step{0x000F, 0x0037}, Step{0x0002, 0x0017}, Step{0x000F, 0x0017}, Step{0x0000, 0x0040}}) {
    CAPTURE(s.cw);
    rig.send(co::encode_rpdo1(2, s.cw, a2));
    rig.advance(12 * kMs);
    const auto t = rig.sync_tpdos();
    REQUIRE(t.size() == 6);
    CHECK(t[1].word == s.sw);
    CHECK(t[1].position_counts == a2);
  }
  // Only node 2 was commanded.
  CHECK(rig.robot.node(0).state == co::Cia402State::SwitchOnDisabled);
}

TEST_CASE("SYNC -> TPDO1 with delay 0: the target sent after SYNC k is the measurement at SYNC k+1, in counts") {
  Rig rig(paper_config(0.0));
  const auto start = rig.bring_up();
  std::vector<std::int32_t> sent;  // target of A3 sent after SYNC k
  std::int32_t target = start[2];
  rig.advance(12 * kMs);
  auto t = rig.sync_tpdos();
  for (int k = 0; k < 200; ++k) {
    REQUIRE(t.size() == 6);
    if (k > 0) {
      CHECK(t[2].position_counts == sent.back());           // measured = last target, exactly
      CHECK(t[0].position_counts == start[0]);              // A1 holds its start (target = start)
      CHECK(t[2].word == 0x0037);
    }
    // A3 moves down at about 40 deg/s, with an odd pattern so a one-cycle shift would show.
    target += (k % 7 == 3) ? 3000 : -(8000 + 37 * (k % 5));
    sent.push_back(target);
    for (int j = 0; j < 6; ++j) {
      rig.send(co::encode_rpdo1(rig.node(j), 0x000F, j == 2 ? target : start[static_cast<std::size_t>(j)]));
    }
    rig.advance(12 * kMs);
    t = rig.sync_tpdos();
  }
  CHECK(t[2].position_counts == sent.back());
  CHECK(rig.robot.stats().faults == 0);

  // A node without a new RPDO keeps its last target.
  rig.advance(12 * kMs);
  t = rig.sync_tpdos();
  CHECK(t[2].position_counts == sent.back());
}

TEST_CASE("a scripted master moving A1 sees exactly what SimDrive gives the loop (delay 0.04 s)") {
  const auto cfg = paper_config(0.04);
  Rig rig(cfg);
  const auto start = rig.bring_up();
  // The reference is SimDrive driven in the loop's order (enable, read, write, read, ...).
  // The robot's enabling SYNC (the last one of bring_up) was the loop's write of target_1,
  // the start in counts; every later SYNC writes the target latched since the one before.
  cms::hal::SimDrive ref(cms::hal::sim_drive_config(cms::core::paper_default(), cfg.q_start_rad));
  REQUIRE(ref.enable() == cms::hal::IoResult::Ok);
  cms::hal::JointMeasurement m;
  REQUIRE(ref.read(m) == cms::hal::IoResult::Ok);
  cms::core::Vec6 latched = cfg.q_start_rad;
  for (int j = 0; j < 6; ++j) latched(j) = static_cast<double>(start[static_cast<std::size_t>(j)]) / 1e6;
  REQUIRE(ref.write(latched) == cms::hal::IoResult::Ok);

  // Targets the plant took, in counts: target_0 is the exact start, target_1 the rounded one.
  std::vector<double> taken{cfg.q_start_rad(0) * 1e6, static_cast<double>(start[0])};
  int compared = 0;
  int max_dev = 0;
  std::int32_t max_move = 0;
  for (int k = 0; k < 400; ++k) {
    rig.advance(12 * kMs);
    REQUIRE(ref.write(latched) == cms::hal::IoResult::Ok);
    REQUIRE(ref.read(m) == cms::hal::IoResult::Ok);
    taken.push_back(latched(0) * 1e6);
    const auto t = rig.sync_tpdos();
    REQUIRE(t.size() == 6);
    for (int j = 0; j < 6; ++j) {
      CAPTURE(k);
      CAPTURE(j);
      CHECK(t[static_cast<std::size_t>(j)].position_counts == counts(m.q_rad(j)));
    }
    max_move = std::max(max_move, std::abs(t[0].position_counts - start[0]));
    // Independent check of the plant: at cycle c, p(t_c - 0.04 s) with d = 3 1/3 cycles
    // is T_{c-3} + (T_{c-4} - T_{c-3}) / 3.
    const std::size_t c = taken.size() - 1;
    if (c >= 4) {
      const double hi = taken[c - 3];
      const double lo = taken[c - 4];
      const auto expect = static_cast<std::int32_t>(std::llround(hi + (lo - hi) / 3.0));
      max_dev = std::max(max_dev, std::abs(t[0].position_counts - expect));
      ++compared;
    }
    // A1: a 10 deg sine over 2.4 s (26 deg/s at most), within qd_max.
    const double q = cfg.q_start_rad(0) + deg2rad(10.0) * std::sin(2.0 * cms::core::kPi * k * 0.012 / 2.4);
    const std::int32_t cq = counts(q);
    latched(0) = static_cast<double>(cq) / 1e6;
    rig.send(co::encode_rpdo1(1, 0x000F, cq));
  }
  CHECK(compared == 398);  // from plant cycle 4 on
  CHECK(max_dev <= 1);  // rounding of the independent formula only
  CHECK(rig.robot.stats().faults == 0);
  CHECK(std::fabs(rig.robot.node(0).q_rad - ref.plant_position_rad()(0)) < 1e-12);
  CHECK(max_move > counts(deg2rad(9.0)));  // it did move
}

TEST_CASE("protection: a target beyond q_max -> EMCY 0x8612 and Fault; fault reset -> EMCY 0x0000") {
  auto cfg = paper_config(0.0);
  cfg.q_start_rad(1) = deg2rad(-42.2);  // A2 just inside its q_max of -42 deg
  Rig rig(cfg);
  const auto start = rig.bring_up();
  const std::int32_t limit_counts = counts(deg2rad(-42.0));  // -733038 (0.29 counts beyond)
  // A target on the limit, rounded to counts, is accepted (one count of slack).
  rig.send(co::encode_rpdo1(2, 0x000F, limit_counts));
  rig.advance(12 * kMs);
  auto t = rig.sync_tpdos();
  CHECK(t[1].position_counts == limit_counts);
  CHECK(t[1].word == 0x0037);
  // 1.29 counts beyond: refused.
  rig.send(co::encode_rpdo1(2, 0x000F, limit_counts + 1));
  rig.advance(12 * kMs);
  const std::size_t m = rig.mark();
  rig.sync();
  const auto frames = rig.robot_hex(m);
  const auto v = le32(limit_counts + 1);
  // The EMCY comes first (the protection acts at the SYNC), then the TPDOs with the fault.
  REQUIRE(frames.size() == 7);
  CHECK(frames[0] == hex(0x082, {0x12, 0x86, 0x21, v[0], v[1], v[2], v[3], 0x00}));
  CHECK(frames[2] == tpdo_hex(2, 0x0008, limit_counts));  // held where it was
  CHECK(rig.robot.node(1).last_emcy == co::kEmcyPositionLimit);
  CHECK(std::string(rig.robot.node(1).fault_text).find("beyond q_max -42.0000 deg") != std::string::npos);
  CHECK(rig.robot.stats().protection_faults == 1);

  // In Fault the drive does not follow; the other drives do.
  rig.send(co::encode_rpdo1(2, 0x000F, limit_counts - 1000));
  rig.send(co::encode_rpdo1(1, 0x000F, start[0] + 1000));
  rig.advance(12 * kMs);
  t = rig.sync_tpdos();
  CHECK(t[1].position_counts == limit_counts);
  CHECK(t[0].position_counts == start[0] + 1000);

  // Fault reset is a rising edge of bit 7: EMCY "error reset", then switch on disabled.
  std::size_t m2 = rig.mark();
  rig.send(co::encode_rpdo1(2, 0x0080, limit_counts));
  CHECK(rig.robot_hex(m2) == std::vector<std::string>{hex(0x082, {0, 0, 0, 0, 0, 0, 0, 0})});
  m2 = rig.mark();
  rig.send(co::encode_rpdo1(2, 0x0080, limit_counts));  // held high: no second edge
  CHECK(rig.robot_hex(m2).empty());
  for (const std::uint16_t cw : {co::kCwShutdown, co::kCwSwitchOn, co::kCwEnableOperation}) {
    rig.send(co::encode_rpdo1(2, cw, limit_counts));
    rig.advance(12 * kMs);
    t = rig.sync_tpdos();
  }
  CHECK(t[1].word == 0x0037);
  rig.send(co::encode_rpdo1(2, 0x000F, limit_counts - 5000));
  rig.advance(12 * kMs);
  t = rig.sync_tpdos();
  CHECK(t[1].position_counts == limit_counts - 5000);
}

TEST_CASE("protection: a step beyond Ts qd_max (1 + margin) -> EMCY 0x8611; below q_min -> 0x8612") {
  Rig rig(paper_config(0.0));
  const auto start = rig.bring_up();
  // A1: qd_max 69 deg/s -> 0.828 deg per 12 ms, +5 % = 0.8694 deg.
  const std::int32_t ok = counts(deg2rad(0.86));
  rig.send(co::encode_rpdo1(1, 0x000F, start[0] + ok));
  rig.advance(12 * kMs);
  auto t = rig.sync_tpdos();
  CHECK(t[0].position_counts == start[0] + ok);
  const std::int32_t too_far = start[0] + ok + counts(deg2rad(0.88));
  rig.send(co::encode_rpdo1(1, 0x000F, too_far));
  rig.advance(12 * kMs);
  const std::size_t m = rig.mark();
  rig.sync();
  const auto frames = rig.robot_hex(m);
  const auto v = le32(too_far);
  REQUIRE(!frames.empty());
  CHECK(frames[0] == hex(0x081, {0x11, 0x86, 0x21, v[0], v[1], v[2], v[3], 0x00}));
  CHECK(std::string(rig.robot.node(0).fault_text).find("beyond qd_max 69.00 deg/s (+5 %)") != std::string::npos);

  // A5 below q_min -58 deg (start 20 deg): reached in small steps, refused at the limit.
  std::int32_t a5 = start[4];
  const std::int32_t step = counts(deg2rad(-0.9));  // within 76 deg/s * 12 ms = 0.912 deg
  int faulted_at = -1;
  for (int k = 0; k < 200 && faulted_at < 0; ++k) {
    a5 += step;
    rig.send(co::encode_rpdo1(5, 0x000F, a5));
    rig.advance(12 * kMs);
    const std::size_t mk = rig.mark();
    rig.sync();
    for (const auto& s : rig.from_robot(mk)) {
      if (s.frame.id == 0x085) faulted_at = k;
    }
  }
  CHECK(faulted_at >= 0);
  CHECK(static_cast<double>(a5) / 1e6 < deg2rad(-58.0));
  CHECK(rig.robot.node(4).last_emcy == co::kEmcyPositionLimit);
  CHECK(rig.robot.node(4).q_rad >= deg2rad(-58.0) - 1e-6);  // never went past the limit
}

TEST_CASE("protection off (--no-limit-fault): the target is followed, counted and logged, no EMCY") {
  auto cfg = paper_config(0.0);
  cfg.faults.fault_on_limit = false;
  cfg.q_start_rad(1) = deg2rad(-42.2);
  Rig rig(cfg);
  rig.bring_up();
  const std::int32_t beyond = counts(deg2rad(-41.9));
  rig.send(co::encode_rpdo1(2, 0x000F, beyond));
  rig.advance(12 * kMs);
  const std::size_t m = rig.mark();
  const auto t = rig.sync_tpdos();
  CHECK(t[1].position_counts == beyond);
  CHECK(t[1].word == 0x0037);
  for (const auto& s : rig.from_robot(m)) CHECK((s.frame.id & 0x780U) != 0x080U);
  CHECK(rig.robot.stats().limit_violations == 1);
  CHECK(rig.robot.stats().faults == 0);
}

TEST_CASE("SYNC watchdog: no SYNC for 3 periods while enabled -> quick stop and EMCY 0x8250") {
  Rig rig(paper_config(0.0));
  rig.bring_up();
  // Gaps up to 3 periods are fine.
  for (const std::int64_t gap : {12 * kMs, 24 * kMs, 36 * kMs, 12 * kMs}) {
    rig.advance(gap);
    rig.sync();
  }
  CHECK(rig.robot.stats().watchdog_trips == 0);
  const std::int64_t last = rig.now();
  std::size_t m = rig.mark();
  rig.advance(36 * kMs);
  for (const auto& s : rig.from_robot(m)) CHECK((s.frame.id & 0x780U) != 0x080U);
  rig.advance(kStepNs);
  const auto frames = rig.from_robot(m);
  std::vector<std::string> emcy;
  for (const auto& s : frames) {
    if ((s.frame.id & 0x780U) == 0x080U) {
      emcy.push_back(hex(s.frame));
      CHECK(s.t_ns == last + 36 * kMs + kStepNs);
    }
  }
  // [50 82][error register: generic + communication][us since the last SYNC u32][00]
  const auto us = le32(36100);
  REQUIRE(emcy.size() == 6);
  for (int j = 0; j < 6; ++j) {
    CHECK(emcy[static_cast<std::size_t>(j)] ==
          hex(0x081U + static_cast<unsigned>(j), {0x50, 0x82, 0x11, us[0], us[1], us[2], us[3], 0}));
  }
  CHECK(rig.robot.stats().watchdog_trips == 6);
  // The next SYNC shows quick stop active; the drives do not follow any more.
  const auto t = rig.sync_tpdos();
  REQUIRE(t.size() == 6);
  for (const auto& p : t) CHECK(p.word == 0x0017);
  CHECK(!rig.robot.node(0).following);
}

TEST_CASE("SYNC watchdog is not armed before operation enabled") {
  Rig rig(paper_config());
  rig.send(co::encode_nmt(co::NmtCommand::Start, 0));
  rig.sync();
  const std::size_t m = rig.mark();
  rig.advance(500 * kMs);
  for (const auto& s : rig.from_robot(m)) CHECK((s.frame.id & 0x780U) != 0x080U);
  CHECK(rig.robot.stats().watchdog_trips == 0);
}

TEST_CASE("a drive outside CSP mode does not follow targets, even when operation enabled") {
  Rig rig(paper_config(0.0));
  rig.send(co::encode_nmt(co::NmtCommand::Start, 0));
  for (const std::uint16_t cw : {co::kCwShutdown, co::kCwSwitchOn, co::kCwEnableOperation}) {
    rig.send(co::encode_rpdo1(1, cw, 0));
    rig.sync();
  }
  rig.send(co::encode_rpdo1(1, 0x000F, 5000));
  rig.advance(12 * kMs);
  const auto t = rig.sync_tpdos();
  CHECK(t[0].word == 0x0037);
  CHECK(t[0].position_counts == 0);
  CHECK(!rig.robot.node(0).following);
}

TEST_CASE("units per joint: sign, zero offset and counts per rad on TPDO1, RPDO1 and 0x6064") {
  auto cfg = paper_config(0.0);
  cfg.units[1] = co::JointUnits{-1, 250000, 100000.0};  // A2: 1e5 counts/rad, reversed, offset
  Rig rig(cfg);
  // q = sign (counts - offset) / cpr  <=>  counts = offset + sign q cpr = 250000 + 157079.6
  const std::int32_t c0 = 250000 + 157080;
  const auto v = le32(c0);
  CHECK(rig.ask(raw(0x602, {0x40, 0x64, 0x60, 0, 0, 0, 0, 0})) == hex(0x582, {0x43, 0x64, 0x60, 0, v[0], v[1], v[2], v[3]}));
  const auto start = rig.bring_up();
  CHECK(start[1] == c0);
  // +1000 counts = -0.01 rad on this joint.
  rig.send(co::encode_rpdo1(2, 0x000F, c0 + 1000));
  rig.advance(12 * kMs);
  const auto t = rig.sync_tpdos();
  CHECK(t[1].position_counts == c0 + 1000);
  CHECK(rig.robot.node(1).q_rad == doctest::Approx(-158080.0 / 1e5).epsilon(1e-12));
}

TEST_CASE("node base: nodes 10..15 answer on their own COB-IDs only") {
  auto cfg = paper_config();
  cfg.node_base = 10;
  Rig rig(cfg);
  const auto boot = rig.robot_hex(0);
  REQUIRE(boot.size() == 6);
  CHECK(boot[0] == hex(0x70A, {0}));
  CHECK(boot[5] == hex(0x70F, {0}));
  CHECK(rig.ask(raw(0x60B, {0x40, 0x61, 0x60, 0, 0, 0, 0, 0})) == hex(0x58B, {0x4F, 0x61, 0x60, 0, 0, 0, 0, 0}));
  const std::size_t m = rig.mark();
  rig.send(raw(0x601, {0x40, 0x61, 0x60, 0, 0, 0, 0, 0}));
  CHECK(rig.robot_hex(m).empty());
}

TEST_CASE("the controller's heartbeat and unrelated frames are counted, error reports logged") {
  Rig rig(paper_config());
  rig.send(co::encode_heartbeat(0x7F, co::NmtState::Operational));
  rig.send(raw(0x3A5, {1, 2, 3}));
  rig.send(raw(0x080, {1}));  // a SYNC with a counter byte is not the protocol's SYNC
  rig.medium.port(1).inject_error(hal::kCanErrBusOff);
  rig.advance(kStepNs);
  CHECK(rig.robot.stats().controller_heartbeats == 1);
  CHECK(rig.robot.stats().foreign_frames == 1);
  CHECK(rig.robot.stats().malformed_frames == 1);
  CHECK(rig.robot.stats().error_frames == 1);
  CHECK(rig.robot.stats().syncs == 0);
}

TEST_CASE("next_event_ns: the next heartbeat, then the watchdog when enabled") {
  Rig rig(paper_config());
  CHECK(rig.robot.next_event_ns() == 100 * kMs);
  rig.bring_up();
  const std::int64_t sync_at = rig.now();
  const std::int64_t next = rig.robot.next_event_ns();
  CHECK(next > rig.now());
  CHECK(next <= sync_at + 36 * kMs + 1);
}
