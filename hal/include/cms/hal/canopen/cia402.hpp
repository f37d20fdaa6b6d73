// CiA 402 power state machine, both sides: the statusword decoding and controlword
// sequence the master uses, and the drive-side machine the simulator runs.
#pragma once

#include <cstdint>

namespace cms::hal::canopen {

// Controlwords of the protocol document.
inline constexpr std::uint16_t kCwShutdown = 0x0006;
inline constexpr std::uint16_t kCwSwitchOn = 0x0007;        //!< also "disable operation" from enabled
inline constexpr std::uint16_t kCwEnableOperation = 0x000F;
inline constexpr std::uint16_t kCwQuickStop = 0x0002;
inline constexpr std::uint16_t kCwDisableVoltage = 0x0000;
inline constexpr std::uint16_t kCwFaultReset = 0x0080;      //!< rising edge of bit 7

inline constexpr std::uint16_t kSwStateMask = 0x006F;

enum class Cia402State : std::uint8_t {
  NotReadyToSwitchOn,  //!< sw & 0x4F == 0x00
  SwitchOnDisabled,    //!< sw & 0x4F == 0x40
  ReadyToSwitchOn,     //!< sw & 0x6F == 0x21
  SwitchedOn,          //!< sw & 0x6F == 0x23
  OperationEnabled,    //!< sw & 0x6F == 0x27
  QuickStopActive,     //!< sw & 0x6F == 0x07
  FaultReactionActive, //!< sw & 0x4F == 0x0F
  Fault,               //!< sw & 0x4F == 0x08
  Unknown,
};

//! The state a statusword reports (CiA 402 table 30).
Cia402State decode_statusword(std::uint16_t statusword) noexcept;
//! Statusword a drive in `s` reports (the state bits; voltage enabled bit 4 set where
//! a real drive sets it). decode_statusword(encode_statusword(s)) == s.
std::uint16_t encode_statusword(Cia402State s) noexcept;
const char* to_string(Cia402State s) noexcept;

//! The controlword that moves a drive from `s` one step toward OperationEnabled
//! (Fault -> fault reset is handled by the caller as a rising edge); 0 if none.
std::uint16_t controlword_toward_enabled(Cia402State s) noexcept;

//! Drive side (the simulator): the transitions a drive makes on a controlword
//! (CiA 402 figure "state machine", transitions 2-16), faults raised by the
//! drive itself (raise_fault) and cleared by a fault-reset rising edge.
class Cia402Machine {
 public:
  Cia402State state() const noexcept { return state_; }
  std::uint16_t statusword() const noexcept { return encode_statusword(state_); }
  //! Applies one received controlword; returns the new state.
  Cia402State on_controlword(std::uint16_t cw) noexcept;
  //! The drive's own fault (protection, watchdog): -> Fault.
  void raise_fault() noexcept { state_ = Cia402State::Fault; }
  //! Boot finished: NotReadyToSwitchOn -> SwitchOnDisabled.
  void boot() noexcept { state_ = Cia402State::SwitchOnDisabled; }
  bool operation_enabled() const noexcept { return state_ == Cia402State::OperationEnabled; }

 private:
  Cia402State state_ = Cia402State::NotReadyToSwitchOn;
  std::uint16_t last_cw_ = 0;
};

}  // namespace cms::hal::canopen
