// Test rig for SimRobot: a LoopbackMedium with a scripted master on port 0, the robot on
// port 1, a manual clock stepped in 100 us, and helpers to read the robot's frames back.
#pragma once

#include "cms/hal/can/loopback_bus.hpp"
#include "cms/hal/canopen/cia402.hpp"
#include "cms/hal/canopen/protocol.hpp"
#include "cms/host_sim/sim_robot.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <string>
#include <vector>

namespace host_sim_test {

namespace hal = cms::hal;
namespace co = cms::hal::canopen;
namespace hs = cms::host_sim;

inline constexpr std::int64_t kMs = 1'000'000;
inline constexpr std::int64_t kStepNs = 100'000;

inline hs::SimRobotConfig paper_config(double delay_s = 0.04) {
  hs::SimRobotConfig c = hs::sim_robot_config(cms::core::paper_default(), cms::core::paper_q0());
  c.delay_s = delay_s;
  return c;
}

//! A frame with the given id and bytes (a request written out byte by byte).
inline hal::CanFrame raw(std::uint32_t id, std::initializer_list<int> bytes) {
  hal::CanFrame f;
  f.id = id;
  f.len = static_cast<std::uint8_t>(bytes.size());
  std::size_t i = 0;
  for (int b : bytes) f.data[i++] = static_cast<std::uint8_t>(b);
  return f;
}

inline std::string hex(const hal::CanFrame& f) {
  char b[64];
  int n = std::snprintf(b, sizeof b, "%03X#", f.id);
  for (std::size_t i = 0; i < f.len; ++i) n += std::snprintf(b + n, sizeof b - static_cast<std::size_t>(n), "%02X", f.data[i]);
  return b;
}

//! candump-style text of a frame: what the tests compare against literals ("182#3700D40817FF").
inline std::string hex(std::uint32_t id, std::initializer_list<int> bytes) { return hex(raw(id, bytes)); }

inline std::int32_t counts(double q_rad) { return static_cast<std::int32_t>(std::llround(q_rad * 1e6)); }

struct Rig {
  explicit Rig(const hs::SimRobotConfig& cfg, bool power = true)
      : medium(clock, kStepNs), robot(medium.port(1), clock, cfg) {
    medium.add_service(hs::SimRobot::loopback_service, &robot);
    if (power) robot.power_on(clock.now_ns());
  }

  hal::ManualMonoClock clock;
  hal::LoopbackMedium medium;
  hs::SimRobot robot;

  std::int64_t now() const { return clock.now_ns(); }
  hal::LoopbackPort& master() { return medium.port(0); }

  //! The master sends; the robot handles it at once (same time stamp).
  void send(const hal::CanFrame& f) {
    REQUIRE(master().send(f) == hal::IoResult::Ok);
    medium.service();
  }
  void sync() { send(co::encode_sync()); }
  //! Time passes in 100 us steps; the robot runs after each.
  void advance(std::int64_t dt_ns) {
    const std::int64_t end = clock.now_ns() + dt_ns;
    while (clock.now_ns() < end) {
      clock.advance(std::min(kStepNs, end - clock.now_ns()));
      medium.service();
    }
  }
  void advance_to(std::int64_t t_ns) { advance(t_ns - clock.now_ns()); }

  //! Index into the trace; frames after it are "new".
  std::size_t mark() const { return medium.trace().size(); }
  //! Frames the robot sent since `from`.
  std::vector<hal::LoopbackMedium::Stamped> from_robot(std::size_t from = 0) const {
    std::vector<hal::LoopbackMedium::Stamped> out;
    const auto& t = medium.trace();
    for (std::size_t i = from; i < t.size(); ++i) {
      if (t[i].port == 1) out.push_back(t[i]);
    }
    return out;
  }
  //! The robot's frames since `from` as candump-style text.
  std::vector<std::string> robot_hex(std::size_t from) const {
    std::vector<std::string> out;
    for (const auto& s : from_robot(from)) out.push_back(hex(s.frame));
    return out;
  }
  //! Exactly one frame answers `request`; its text.
  std::string ask(const hal::CanFrame& request) {
    const std::size_t m = mark();
    send(request);
    const auto r = robot_hex(m);
    REQUIRE_MESSAGE(r.size() == 1, "request " << hex(request) << " got " << r.size() << " answers");
    return r[0];
  }
  //! Sends SYNC; the TPDO1 of each node (decoded) the robot sent right after it.
  std::vector<co::Pdo1> sync_tpdos() {
    const std::size_t m = mark();
    sync();
    std::vector<co::Pdo1> out;
    for (const auto& s : from_robot(m)) {
      co::Pdo1 p;
      if (co::decode_tpdo1(s.frame, p)) out.push_back(p);
    }
    return out;
  }

  std::uint8_t node(int joint) const { return static_cast<std::uint8_t>(robot.config().node_base + joint); }

  //! Protocol start-up for all six drives: NMT start, 0x6060 := 8, then 0x0006,
  //! 0x0007, 0x000F with target = actual, a SYNC after each (12 ms apart). Returns
  //! the start position in counts per joint, read from 0x6064.
  std::vector<std::int32_t> bring_up() {
    send(co::encode_nmt(co::NmtCommand::Start, 0));
    std::vector<std::int32_t> start;
    for (int j = 0; j < hs::kNodes; ++j) {
      co::SdoResponse r;
      send(co::encode_sdo_download(node(j), co::kObjModesOfOperation, 0, 8, 1));
      const std::size_t m = mark();
      send(co::encode_sdo_upload(node(j), co::kObjPositionActual, 0));
      const auto answers = from_robot(m);
      REQUIRE(answers.size() == 1);
      REQUIRE(co::decode_sdo_response(answers[0].frame, r));
      start.push_back(static_cast<std::int32_t>(r.value));
    }
    for (const std::uint16_t cw : {co::kCwShutdown, co::kCwSwitchOn, co::kCwEnableOperation}) {
      for (int j = 0; j < hs::kNodes; ++j) send(co::encode_rpdo1(node(j), cw, start[static_cast<std::size_t>(j)]));
      advance(12 * kMs);
      sync();
    }
    return start;
  }
};

}  // namespace host_sim_test
