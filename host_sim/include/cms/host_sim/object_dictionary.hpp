// The object dictionary of one simulated drive: exactly the protocol's objects, with
// CiA 301 expedited-SDO access rules (sizes, read-only, sub-indices, value ranges).
#pragma once

#include <cstdint>

namespace cms::host_sim {

// CiA 301 abort codes for a size that does not match the object (protocol.hpp has the others).
inline constexpr std::uint32_t kSdoAbortLengthMismatch = 0x06070010;
inline constexpr std::uint32_t kSdoAbortLengthTooHigh = 0x06070012;
inline constexpr std::uint32_t kSdoAbortLengthTooLow = 0x06070013;

//! Values the SDO server reads and writes; the drive keeps them, the dictionary
//! only checks and converts (protocol, "Start-up": 0x6060, 0x6061, 0x60C2, 0x1017, 0x6064).
struct OdValues {
  std::uint16_t heartbeat_ms = 100;        //!< 0x1017
  std::uint16_t controlword = 0;           //!< 0x6040 (last received)
  std::uint16_t statusword = 0;            //!< 0x6041
  std::int8_t mode = 0;                    //!< 0x6060 (0 = no mode until the master sets CSP)
  std::int8_t mode_display = 0;            //!< 0x6061
  std::int32_t position_counts = 0;        //!< 0x6064
  std::int32_t target_counts = 0;          //!< 0x607A
  std::uint8_t ip_mantissa = 12;           //!< 0x60C2:1
  std::int8_t ip_exponent = -3;            //!< 0x60C2:2
};

//! What a successful write changed, so the drive can react (controlword -> CiA 402
//! machine, heartbeat period -> producer timer, target -> latched for the next SYNC).
enum class OdWrite : std::uint8_t { None, Heartbeat, Controlword, Mode, Target, InterpolationPeriod };

//! Expedited upload: 0 and value/size (1, 2 or 4 bytes) or the abort code.
std::uint32_t od_read(const OdValues& od, std::uint16_t index, std::uint8_t sub, std::uint32_t& value,
                      std::uint8_t& size_bytes) noexcept;

//! Expedited download of `value` with `size_bytes` (0 = size not indicated: the
//! object's own size is taken). 0 and what changed, or the abort code (od untouched).
std::uint32_t od_write(OdValues& od, std::uint16_t index, std::uint8_t sub, std::uint32_t value,
                       std::uint8_t size_bytes, OdWrite& changed) noexcept;

//! Interpolation period 0x60C2 in seconds: mantissa * 10^exponent.
double interpolation_period_s(const OdValues& od) noexcept;

}  // namespace cms::host_sim
