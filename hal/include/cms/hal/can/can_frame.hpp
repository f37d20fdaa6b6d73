// The CAN frame as the master, the drives' simulator and the buses exchange it.
// Our own type: Linux's struct can_frame appears only inside the SocketCAN backend.
#pragma once

#include <array>
#include <cstdint>

namespace cms::hal {

//! Kinds of bus error the backend reports (decoded from Linux error frames by
//! the SocketCAN backend; the loopback bus can inject them in tests).
enum CanErrorBits : std::uint32_t {
  kCanErrNone = 0,
  kCanErrTxTimeout = 1U << 0,     //!< CAN_ERR_TX_TIMEOUT
  kCanErrLostArbitration = 1U << 1,
  kCanErrController = 1U << 2,    //!< CAN_ERR_CRTL: rx/tx overflow, error warning/passive
  kCanErrProtocol = 1U << 3,      //!< CAN_ERR_PROT
  kCanErrTransceiver = 1U << 4,   //!< CAN_ERR_TRX
  kCanErrNoAck = 1U << 5,         //!< CAN_ERR_ACK
  kCanErrBusOff = 1U << 6,        //!< CAN_ERR_BUSOFF
  kCanErrBusError = 1U << 7,      //!< CAN_ERR_BUSERROR
  kCanErrRestarted = 1U << 8,     //!< CAN_ERR_RESTARTED
};

//! Classic CAN 2.0A data frame (11-bit identifier, up to 8 bytes) or, with
//! `error` != 0, an error report of the bus backend (then id and data are the
//! backend's raw error frame, kept for the log).
struct CanFrame {
  std::uint32_t id = 0;          //!< 11-bit COB-ID
  std::uint8_t len = 0;          //!< 0..8
  bool rtr = false;              //!< remote request (never used by the protocol; counted as unexpected)
  std::uint32_t error = kCanErrNone;  //!< CanErrorBits; nonzero = an error frame, not data
  std::array<std::uint8_t, 8> data{};
};

inline bool is_error(const CanFrame& f) noexcept { return f.error != kCanErrNone; }

}  // namespace cms::hal
