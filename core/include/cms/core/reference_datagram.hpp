// Wire format of the live reference stream (shared/design/reference-stream.md):
// the 120-byte little-endian "CMSR" v1 datagram, its CRC-32 and sequence order.
#pragma once

#include "cms/core/types.hpp"

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

namespace cms::core {

inline constexpr std::size_t kRefDatagramSize = 120;
inline constexpr std::uint16_t kRefVersion = 1;
inline constexpr std::uint16_t kRefFlagVelocity = 1U << 0;  //!< rd_dot fields are meaningful
inline constexpr std::uint16_t kRefKnownFlags = kRefFlagVelocity;

//! Byte offsets of the contract table; the CRC covers [0, kRefOffCrc).
inline constexpr std::size_t kRefOffMagic = 0;
inline constexpr std::size_t kRefOffVersion = 4;
inline constexpr std::size_t kRefOffFlags = 6;
inline constexpr std::size_t kRefOffSequence = 8;
inline constexpr std::size_t kRefOffTimestamp = 12;
inline constexpr std::size_t kRefOffRd = 20;
inline constexpr std::size_t kRefOffRdDot = 68;
inline constexpr std::size_t kRefOffCrc = 116;

using RefDatagramBytes = std::array<std::uint8_t, kRefDatagramSize>;

//! One decoded sample; the version is implied (only v1 decodes).
struct RefDatagram {
  std::uint16_t flags = 0;
  std::uint32_t sequence = 0;
  std::uint64_t sender_time_ns = 0;  //!< sender's monotonic clock: for logs only, never for control
  Vec6 r_d = Vec6::Zero();           //!< [R m, alpha rad, z m, roll, pitch, yaw rad]
  Vec6 rd_dot = Vec6::Zero();        //!< per second, same order; meaningful only with kRefFlagVelocity

  bool velocity_valid() const noexcept { return (flags & kRefFlagVelocity) != 0U; }
};

//! Why a datagram was rejected, in the order decode checks (reference-stream.md list).
enum class DatagramError : std::uint8_t {
  None = 0,
  WrongSize,
  BadMagic,
  BadVersion,
  UnknownFlags,
  BadCrc,
  NonFinite,
};

//! Stable snake_case name ("wrong_size", ...), the same as the receiver's counter names.
const char* datagram_error_name(DatagramError e) noexcept;

//! CRC-32 as zlib's crc32(0, data, len): reflected polynomial 0xEDB88320, init and
//! final xor 0xFFFFFFFF. crc32("123456789") = 0xCBF43926.
std::uint32_t crc32(std::span<const std::uint8_t> data) noexcept;

//! Writes the full datagram (magic, version 1, d.flags as given, CRC over bytes 0..115).
//! Flags are not masked so tests and fault injectors can produce unknown bits on purpose.
void encode_datagram(const RefDatagram& d, std::span<std::uint8_t, kRefDatagramSize> out) noexcept;

//! Checks size, magic, version, flags, CRC, then that all twelve numbers are finite
//! (the rd_dot fields too, even without the velocity flag: the contract says "any").
//! `out` is written only when the result is DatagramError::None.
DatagramError decode_datagram(std::span<const std::uint8_t> bytes, RefDatagram& out) noexcept;

//! RFC 1982 serial-number order on 32 bits: a is newer than b when a != b and
//! (a - b) mod 2^32 < 2^31. The exact half-way distance counts as not newer.
constexpr bool seq_newer(std::uint32_t a, std::uint32_t b) noexcept {
  const std::uint32_t d = a - b;  // unsigned: wraps by definition
  return d != 0U && d < 0x80000000U;
}

}  // namespace cms::core
