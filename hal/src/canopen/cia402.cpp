// CiA 402 power state machine (protocol, "Start-up and shut-down"): statusword table,
// the master's controlword sequence, and the drive-side transitions the simulator runs.
#include "cms/hal/canopen/cia402.hpp"

namespace cms::hal::canopen {
namespace {

// Controlword bits (CiA 402 controlword 0x6040).
constexpr std::uint16_t kCwBitSwitchOn = 0x0001;
constexpr std::uint16_t kCwBitEnableVoltage = 0x0002;
constexpr std::uint16_t kCwBitQuickStop = 0x0004;  // active low
constexpr std::uint16_t kCwBitEnableOperation = 0x0008;
constexpr std::uint16_t kCwBitFaultReset = 0x0080;

//! The device control command a controlword carries (CiA 402 table "device control
//! commands"), decoded in the priority the table implies: bit 7 first, then disable
//! voltage, quick stop, shutdown, switch on, enable operation.
enum class Command : std::uint8_t { FaultReset, DisableVoltage, QuickStop, Shutdown, SwitchOn, EnableOperation };

Command command_of(std::uint16_t cw) noexcept {
  if ((cw & kCwBitFaultReset) != 0) return Command::FaultReset;
  if ((cw & kCwBitEnableVoltage) == 0) return Command::DisableVoltage;
  if ((cw & kCwBitQuickStop) == 0) return Command::QuickStop;
  if ((cw & kCwBitSwitchOn) == 0) return Command::Shutdown;
  if ((cw & kCwBitEnableOperation) == 0) return Command::SwitchOn;  // also "disable operation"
  return Command::EnableOperation;
}

}  // namespace

Cia402State decode_statusword(std::uint16_t sw) noexcept {
  switch (sw & 0x004FU) {
    case 0x0000: return Cia402State::NotReadyToSwitchOn;
    case 0x0040: return Cia402State::SwitchOnDisabled;
    case 0x000F: return Cia402State::FaultReactionActive;
    case 0x0008: return Cia402State::Fault;
    default: break;
  }
  switch (sw & kSwStateMask) {
    case 0x0021: return Cia402State::ReadyToSwitchOn;
    case 0x0023: return Cia402State::SwitchedOn;
    case 0x0027: return Cia402State::OperationEnabled;
    case 0x0007: return Cia402State::QuickStopActive;
    default: return Cia402State::Unknown;
  }
}

std::uint16_t encode_statusword(Cia402State s) noexcept {
  // Bit 4 (voltage enabled) where the power stage is on; bit 5 (quick stop, active
  // low) set in the states where no quick stop is in progress.
  switch (s) {
    case Cia402State::NotReadyToSwitchOn: return 0x0000;
    case Cia402State::SwitchOnDisabled: return 0x0040;
    case Cia402State::ReadyToSwitchOn: return 0x0021;
    case Cia402State::SwitchedOn: return 0x0033;
    case Cia402State::OperationEnabled: return 0x0037;
    case Cia402State::QuickStopActive: return 0x0017;
    case Cia402State::FaultReactionActive: return 0x001F;
    case Cia402State::Fault: return 0x0008;
    case Cia402State::Unknown: break;
  }
  return 0x004F;  // no row of the table
}

const char* to_string(Cia402State s) noexcept {
  switch (s) {
    case Cia402State::NotReadyToSwitchOn: return "not ready to switch on";
    case Cia402State::SwitchOnDisabled: return "switch on disabled";
    case Cia402State::ReadyToSwitchOn: return "ready to switch on";
    case Cia402State::SwitchedOn: return "switched on";
    case Cia402State::OperationEnabled: return "operation enabled";
    case Cia402State::QuickStopActive: return "quick stop active";
    case Cia402State::FaultReactionActive: return "fault reaction active";
    case Cia402State::Fault: return "fault";
    case Cia402State::Unknown: break;
  }
  return "unknown state";
}

std::uint16_t controlword_toward_enabled(Cia402State s) noexcept {
  switch (s) {
    case Cia402State::SwitchOnDisabled: return kCwShutdown;          // transition 2
    case Cia402State::ReadyToSwitchOn: return kCwSwitchOn;           // 3
    case Cia402State::SwitchedOn:                                    // 4
    case Cia402State::OperationEnabled: return kCwEnableOperation;   // stay
    case Cia402State::QuickStopActive: return kCwDisableVoltage;     // 12, then up again from 2
    default: return 0;  // the drive moves by itself, or needs a fault reset
  }
}

Cia402State Cia402Machine::on_controlword(std::uint16_t cw) noexcept {
  const bool reset_edge = (cw & kCwBitFaultReset) != 0 && (last_cw_ & kCwBitFaultReset) == 0;
  last_cw_ = cw;
  const Command c = command_of(cw);
  using S = Cia402State;
  switch (state_) {
    case S::NotReadyToSwitchOn:  // waits for boot()
    case S::Unknown:
      break;
    case S::SwitchOnDisabled:
      if (c == Command::Shutdown) state_ = S::ReadyToSwitchOn;  // 2
      break;
    case S::ReadyToSwitchOn:
      // Switch on is bits 0-2 set with bit 3 "don't care": 0x000F also switches on (3).
      if (c == Command::SwitchOn || c == Command::EnableOperation) state_ = S::SwitchedOn;
      else if (c == Command::DisableVoltage || c == Command::QuickStop) state_ = S::SwitchOnDisabled;  // 7
      break;
    case S::SwitchedOn:
      if (c == Command::EnableOperation) state_ = S::OperationEnabled;  // 4
      else if (c == Command::Shutdown) state_ = S::ReadyToSwitchOn;    // 6
      else if (c == Command::DisableVoltage || c == Command::QuickStop) state_ = S::SwitchOnDisabled;  // 10
      break;
    case S::OperationEnabled:
      if (c == Command::SwitchOn) state_ = S::SwitchedOn;             // 5 (disable operation)
      else if (c == Command::Shutdown) state_ = S::ReadyToSwitchOn;   // 8
      else if (c == Command::DisableVoltage) state_ = S::SwitchOnDisabled;  // 9
      else if (c == Command::QuickStop) state_ = S::QuickStopActive;  // 11
      break;
    case S::QuickStopActive:
      // Held until voltage is removed (12); transition 16 (back to enabled) is
      // optional in CiA 402 and this drive does not offer it.
      if (c == Command::DisableVoltage) state_ = S::SwitchOnDisabled;
      break;
    case S::FaultReactionActive:
      state_ = S::Fault;  // 14: the reaction has completed by the next command
      break;
    case S::Fault:
      if (reset_edge) state_ = S::SwitchOnDisabled;  // 15
      break;
  }
  return state_;
}

}  // namespace cms::hal::canopen
