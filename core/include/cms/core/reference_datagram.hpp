// Wire format of the live reference stream (docs/reference-stream.md): the 120-byte
// "CMSR" v1 datagram with its CRC-32, the 156-byte v2 layout, and sequence order.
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

//! Version 2: the v1 fields up to offset 116, then the sender's wall-clock time and an
//! HMAC-SHA-256 tag over [0, kRefV2OffTag). The MAC itself is not computed here (core
//! stays free of the crypto library): encode leaves the tag to the caller, and decode
//! must only be trusted after the caller has verified the tag.
inline constexpr std::size_t kRefV2DatagramSize = 156;
inline constexpr std::uint16_t kRefVersion2 = 2;
inline constexpr std::size_t kRefV2OffWallTime = 116;  //!< u64 ns since the Unix epoch (CLOCK_REALTIME)
inline constexpr std::size_t kRefV2OffTag = 124;
inline constexpr std::size_t kRefV2TagSize = 32;
inline constexpr std::size_t kRefV2KeySize = 32;
static_assert(kRefV2OffTag + kRefV2TagSize == kRefV2DatagramSize, "v2 layout: the tag ends the datagram");

using RefDatagramV2Bytes = std::array<std::uint8_t, kRefV2DatagramSize>;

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

//! The version field of anything that starts with the magic; 0 when it is too short for
//! one or the magic is wrong (no version is 0). Reads nothing else.
std::uint16_t datagram_version(std::span<const std::uint8_t> bytes) noexcept;

//! Writes bytes [0, kRefV2OffTag) of a v2 datagram (magic, version 2, d's fields, the
//! wall-clock time) and zeroes the tag, which the caller then computes over those bytes.
void encode_datagram_v2_body(const RefDatagram& d, std::uint64_t wall_time_ns,
                             std::span<std::uint8_t, kRefV2DatagramSize> out) noexcept;

//! Checks size (156), magic, version 2, flags and finiteness, NOT the tag: the caller
//! verifies the tag first. `out` and `wall_time_ns` are written only on None.
DatagramError decode_datagram_v2_body(std::span<const std::uint8_t> bytes, RefDatagram& out,
                                      std::uint64_t& wall_time_ns) noexcept;

//! RFC 1982 serial-number order on 32 bits: a is newer than b when a != b and
//! (a - b) mod 2^32 < 2^31. The exact half-way distance counts as not newer.
constexpr bool seq_newer(std::uint32_t a, std::uint32_t b) noexcept {
  const std::uint32_t d = a - b;  // unsigned: wraps by definition
  return d != 0U && d < 0x80000000U;
}

}  // namespace cms::core
