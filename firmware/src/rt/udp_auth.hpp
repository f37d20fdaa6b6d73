// Authentication of the v2 reference stream: the shared key, read and checked from its
// file before anything moves, and the HMAC-SHA-256 tag of a datagram (libsodium).
#pragma once

#include "outcome.hpp"

#include "cms/core/reference_datagram.hpp"

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

namespace cms::app {

struct StreamKey {
  std::array<std::uint8_t, core::kRefV2KeySize> bytes{};
};

//! 64 hex digits (either case), then nothing but whitespace. `where` names the source
//! in the message ("key file 'F'").
Outcome<StreamKey> parse_stream_key(std::string_view text, const std::string& where);

//! Reads the key file. Refused: not a regular file, any permission bit for group or
//! others (mode & 077: a key others can read is no secret), a content parse_stream_key
//! refuses. Also starts libsodium. Messages name the file and what was expected.
Outcome<StreamKey> load_stream_key(const std::string& path);

//! Starts libsodium (idempotent, thread-safe); false only if it cannot run at all.
bool crypto_start() noexcept;

//! The complete v2 datagram: body as core encodes it, tag over bytes [0, 124).
void sign_datagram_v2(const core::RefDatagram& d, std::uint64_t wall_time_ns, const StreamKey& key,
                      std::span<std::uint8_t, core::kRefV2DatagramSize> out) noexcept;

//! Whether the tag at offset 124 is the HMAC-SHA-256 of bytes [0, 124) under `key`,
//! compared in constant time. Allocation-free: safe in the cycle.
bool tag_valid(std::span<const std::uint8_t, core::kRefV2DatagramSize> bytes, const StreamKey& key) noexcept;

}  // namespace cms::app
