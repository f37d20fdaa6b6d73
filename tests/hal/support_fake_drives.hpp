// Six scripted CiA 402 drives on a LoopbackMedium port, for CanDrive's unit tests:
// NMT, SDO, heartbeats, TPDO on SYNC, RPDO latch, and faults the test injects.
#pragma once

#include "cms/hal/can/loopback_bus.hpp"
#include "cms/hal/canopen/cia402.hpp"
#include "cms/hal/canopen/protocol.hpp"

#include <array>
#include <cstddef>
#include <cstdint>

namespace cms::test {

//! What the drives do differently from a healthy set (by 0-based joint index).
struct FakeDriveScript {
  std::array<std::int32_t, 6> start_counts{};
  std::int64_t boot_at_ns = 5'000'000;
  std::uint32_t never_boot = 0;      //!< bit i: joint i never sends boot-up or heartbeat
  std::uint32_t start_in_fault = 0;  //!< bit i: CiA 402 Fault after boot (needs a fault reset)
  std::uint32_t sticky_fault = 0;    //!< bit i: a fault reset leaves it in Fault again
  // One SDO object of one joint answers with an abort, or not at all.
  int abort_joint = -1;
  std::uint16_t abort_index = 0;
  std::uint8_t abort_sub = 0;
  std::uint32_t abort_code = 0;
  int silent_sdo_joint = -1;
  std::uint16_t silent_sdo_index = 0;
  int mode_display_joint = -1;  //!< this joint's 0x6061 reads mode_display_value
  std::int8_t mode_display_value = 0;
};

class FakeDrives {
 public:
  FakeDrives(hal::LoopbackMedium& medium, std::size_t port, std::uint8_t node_base, const FakeDriveScript& script);

  // Injections, effective from the next service.
  void raise_fault(std::size_t j) { nodes_[j].machine.raise_fault(); }
  void send_emcy(std::size_t j, std::uint16_t code, std::uint8_t reg);
  void drop_tpdos(std::size_t j, int n) { nodes_[j].drop = n; }
  //! The next `n` TPDOs of joint j go out `delay_ns` after their SYNC.
  void delay_tpdos(std::size_t j, int n, std::int64_t delay_ns) {
    nodes_[j].delay_n = n;
    nodes_[j].delay_ns = delay_ns;
  }
  void stop_heartbeat(std::size_t j) { nodes_[j].hb_stopped = true; }
  //! Heartbeats of joint j carry `s` instead of the node's NMT state.
  void heartbeat_state(std::size_t j, hal::canopen::NmtState s) {
    nodes_[j].hb_override = true;
    nodes_[j].hb_state = s;
  }

  hal::canopen::Cia402State state(std::size_t j) const { return nodes_[j].machine.state(); }
  hal::canopen::NmtState nmt(std::size_t j) const { return nodes_[j].nmt; }
  std::int32_t position(std::size_t j) const { return nodes_[j].pos; }
  std::int8_t mode(std::size_t j) const { return nodes_[j].mode; }
  std::uint8_t ip_mantissa(std::size_t j) const { return nodes_[j].ip_mantissa; }
  std::int8_t ip_exponent(std::size_t j) const { return nodes_[j].ip_exponent; }
  std::uint16_t heartbeat_ms(std::size_t j) const { return nodes_[j].hb_ms; }
  std::uint64_t syncs() const { return syncs_; }

 private:
  struct Node {
    bool booted = false;
    hal::canopen::NmtState nmt = hal::canopen::NmtState::BootUp;
    hal::canopen::Cia402Machine machine;
    std::int32_t pos = 0;
    bool rpdo_pending = false;
    std::uint16_t cw = 0;
    std::int32_t target = 0;
    std::int8_t mode = 0;
    std::uint8_t ip_mantissa = 0;
    std::int8_t ip_exponent = 0;
    std::uint16_t hb_ms = 0;
    std::int64_t next_hb_ns = 0;
    bool hb_stopped = false;
    bool hb_override = false;
    hal::canopen::NmtState hb_state = hal::canopen::NmtState::Operational;
    int drop = 0;
    int delay_n = 0;
    std::int64_t delay_ns = 0;
  };
  struct Timed {
    std::int64_t due_ns = 0;
    hal::CanFrame frame{};
  };

  static void service_fn(void* self, std::int64_t now_ns) { static_cast<FakeDrives*>(self)->service(now_ns); }
  void service(std::int64_t now_ns);
  void on_frame(const hal::CanFrame& f, std::int64_t now_ns);
  void on_sync(std::int64_t now_ns);
  void on_sdo(std::size_t j, const hal::canopen::SdoRequest& r, std::int64_t now_ns);
  void send(const hal::CanFrame& f) { port_.send(f); }
  std::uint8_t node(std::size_t j) const { return static_cast<std::uint8_t>(base_ + j); }

  hal::LoopbackPort& port_;
  std::uint8_t base_;
  FakeDriveScript script_;
  std::array<Node, 6> nodes_{};
  std::array<Timed, 32> timed_{};  //!< delayed TPDOs; fixed so the rig allocates nothing per cycle
  std::size_t n_timed_ = 0;
  std::uint64_t syncs_ = 0;
};

}  // namespace cms::test
