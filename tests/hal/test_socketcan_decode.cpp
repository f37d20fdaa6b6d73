// Unit test of the SocketCAN error-frame decoder against the kernel's constants, spelled
// out from <linux/can.h> and <linux/can/error.h> (Linux 6.1) so a mapping slip shows.
#include "cms/hal/can/socketcan_bus.hpp"

#include <doctest/doctest.h>

#include <array>
#include <cstdint>
#include <string>

using namespace cms::hal;

namespace {
// <linux/can.h>
constexpr std::uint32_t CAN_ERR_FLAG = 0x20000000U;
constexpr std::uint32_t CAN_EFF_FLAG = 0x80000000U;
// <linux/can/error.h>: error classes in can_id
constexpr std::uint32_t CAN_ERR_TX_TIMEOUT = 0x001U;
constexpr std::uint32_t CAN_ERR_LOSTARB = 0x002U;
constexpr std::uint32_t CAN_ERR_CRTL = 0x004U;
constexpr std::uint32_t CAN_ERR_PROT = 0x008U;
constexpr std::uint32_t CAN_ERR_TRX = 0x010U;
constexpr std::uint32_t CAN_ERR_ACK = 0x020U;
constexpr std::uint32_t CAN_ERR_BUSOFF = 0x040U;
constexpr std::uint32_t CAN_ERR_BUSERROR = 0x080U;
constexpr std::uint32_t CAN_ERR_RESTARTED = 0x100U;
constexpr std::uint32_t CAN_ERR_CNT = 0x200U;
// data[1], controller status
constexpr std::uint8_t CAN_ERR_CRTL_UNSPEC = 0x00;
constexpr std::uint8_t CAN_ERR_CRTL_RX_OVERFLOW = 0x01;
constexpr std::uint8_t CAN_ERR_CRTL_TX_WARNING = 0x08;
constexpr std::uint8_t CAN_ERR_CRTL_TX_PASSIVE = 0x20;
constexpr std::uint8_t CAN_ERR_CRTL_ACTIVE = 0x40;
// data[2], protocol error type
constexpr std::uint8_t CAN_ERR_PROT_STUFF = 0x04;
constexpr std::size_t CAN_ERR_DLC = 8;

std::uint32_t decode(std::uint32_t class_bits, std::array<std::uint8_t, 8> d = {}) {
  return decode_error_frame(CAN_ERR_FLAG | class_bits, d.data(), CAN_ERR_DLC);
}
}  // namespace

TEST_CASE("each kernel error class maps to its CanErrorBits") {
  CHECK(decode(CAN_ERR_TX_TIMEOUT) == kCanErrTxTimeout);
  CHECK(decode(CAN_ERR_LOSTARB) == kCanErrLostArbitration);
  CHECK(decode(CAN_ERR_CRTL) == kCanErrController);
  CHECK(decode(CAN_ERR_PROT, {0, 0, CAN_ERR_PROT_STUFF, 0, 0, 0, 0, 0}) == kCanErrProtocol);
  CHECK(decode(CAN_ERR_TRX) == kCanErrTransceiver);
  CHECK(decode(CAN_ERR_ACK) == kCanErrNoAck);
  CHECK(decode(CAN_ERR_BUSOFF) == kCanErrBusOff);
  CHECK(decode(CAN_ERR_BUSERROR) == kCanErrBusError);
  CHECK(decode(CAN_ERR_RESTARTED) == kCanErrRestarted);
}

TEST_CASE("several classes in one frame are all reported") {
  // A controller going bus-off typically says: error passive, then bus-off, with the
  // protocol violation that caused it.
  const std::uint32_t bits =
      decode(CAN_ERR_BUSOFF | CAN_ERR_CRTL | CAN_ERR_PROT,
             {0, CAN_ERR_CRTL_TX_PASSIVE, CAN_ERR_PROT_STUFF, 0, 0, 0, 0x80, 0});
  CHECK(bits == (kCanErrBusOff | kCanErrController | kCanErrProtocol));
}

TEST_CASE("controller status: problems count, recovery to error active does not") {
  CHECK(decode(CAN_ERR_CRTL, {0, CAN_ERR_CRTL_RX_OVERFLOW, 0, 0, 0, 0, 0, 0}) == kCanErrController);
  CHECK(decode(CAN_ERR_CRTL, {0, CAN_ERR_CRTL_TX_WARNING, 0, 0, 0, 0, 0, 0}) == kCanErrController);
  CHECK(decode(CAN_ERR_CRTL, {0, CAN_ERR_CRTL_UNSPEC, 0, 0, 0, 0, 0, 0}) == kCanErrController);
  CHECK(decode(CAN_ERR_CRTL, {0, CAN_ERR_CRTL_ACTIVE, 0, 0, 0, 0, 0, 0}) == kCanErrNone);
  // Active together with a warning is still a warning.
  CHECK(decode(CAN_ERR_CRTL, {0, CAN_ERR_CRTL_ACTIVE | CAN_ERR_CRTL_TX_WARNING, 0, 0, 0, 0, 0, 0}) ==
        kCanErrController);
  // Without the detail byte the status is unknown: a problem.
  const std::uint8_t none[1] = {0};
  CHECK(decode_error_frame(CAN_ERR_FLAG | CAN_ERR_CRTL, none, 1) == kCanErrController);
  CHECK(decode_error_frame(CAN_ERR_FLAG | CAN_ERR_CRTL, nullptr, 0) == kCanErrController);
}

TEST_CASE("frames that report nothing we act on decode to none") {
  // Error counters only (CAN_ERR_CNT, data[6..7]).
  CHECK(decode(CAN_ERR_CNT, {0, 0, 0, 0, 0, 0, 96, 0}) == kCanErrNone);
  // A data frame, even an extended one with the same bit pattern, is not an error report.
  const std::uint8_t d[8] = {};
  CHECK(decode_error_frame(CAN_ERR_BUSOFF, d, 8) == kCanErrNone);
  CHECK(decode_error_frame(CAN_EFF_FLAG | CAN_ERR_BUSOFF, d, 8) == kCanErrNone);
}

// The build machines' kernel has no CAN: there, opening any interface must say so and
// point to the way out (on a kernel with CAN, tests/vcan covers open()).
TEST_CASE("on a kernel without SocketCAN, open() says so and what to do" *
          doctest::skip(kernel_has_socketcan())) {
  SteadyMonoClock clock;
  SocketCanBus bus(clock);
  std::array<char, 256> why{};
  CHECK_FALSE(bus.open("vcan0", nullptr, 0, why.data(), why.size()));
  CHECK(std::string(why.data()) ==
        "this kernel has no SocketCAN (socket(PF_CAN): Address family not supported by "
        "protocol); see tests/vcan/README or use --drive sim");
  CHECK_FALSE(bus.is_open());
}
