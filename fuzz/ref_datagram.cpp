// Fuzz target: the CMSR v1 reference datagram decoder (reference-stream.md) on any bytes,
// with the encode -> decode round trip and the rejection order of the contract.
#include "fuzz_support.hpp"

#include "cms/core/reference_datagram.hpp"

#include <array>
#include <cmath>
#include <cstring>
#include <span>

using namespace cms::core;

namespace {

bool same_bits(const Vec6& a, const Vec6& b) { return std::memcmp(a.data(), b.data(), sizeof(double) * kTask) == 0; }

//! Decodes `bytes` and checks everything the contract says about the verdict.
void check_decode(std::span<const std::uint8_t> bytes) {
  RefDatagram sentinel;
  sentinel.flags = 0xA5A5;
  sentinel.sequence = 0xDEADBEEF;
  sentinel.sender_time_ns = 42;
  sentinel.r_d.setConstant(-7.0);
  sentinel.rd_dot.setConstant(7.0);
  RefDatagram d = sentinel;
  const DatagramError e = decode_datagram(bytes, d);
  const char* name = datagram_error_name(e);
  CMS_FUZZ_CHECK(name != nullptr && name[0] != '\0' && std::strcmp(name, "unknown") != 0,
                 "every verdict has a reason name");
  CMS_FUZZ_CHECK((e == DatagramError::WrongSize) == (bytes.size() != kRefDatagramSize),
                 "wrong size is reported exactly for sizes other than 120");
  if (e != DatagramError::None) {
    CMS_FUZZ_CHECK(std::strcmp(name, "none") != 0, "a rejection names its reason");
    CMS_FUZZ_CHECK(d.flags == sentinel.flags && d.sequence == sentinel.sequence &&
                       d.sender_time_ns == sentinel.sender_time_ns && same_bits(d.r_d, sentinel.r_d) &&
                       same_bits(d.rd_dot, sentinel.rd_dot),
                   "a rejected datagram leaves the output untouched");
    return;
  }
  CMS_FUZZ_CHECK(bytes[0] == 'C' && bytes[1] == 'M' && bytes[2] == 'S' && bytes[3] == 'R', "accepted magic is CMSR");
  CMS_FUZZ_CHECK(bytes[4] == 1 && bytes[5] == 0, "accepted version is 1");
  CMS_FUZZ_CHECK((d.flags & ~kRefKnownFlags) == 0U, "accepted flags are known flags");
  CMS_FUZZ_CHECK(d.r_d.allFinite() && d.rd_dot.allFinite(), "accepted numbers are finite");
  std::uint32_t crc = 0;
  for (std::size_t i = 0; i < 4; ++i) crc |= static_cast<std::uint32_t>(bytes[kRefOffCrc + i]) << (8U * i);
  CMS_FUZZ_CHECK(crc == crc32(bytes.first(kRefOffCrc)), "accepted CRC matches");
  RefDatagramBytes again{};
  encode_datagram(d, again);
  CMS_FUZZ_CHECK(std::memcmp(again.data(), bytes.data(), kRefDatagramSize) == 0,
                 "decode -> encode reproduces the datagram byte for byte");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::uint8_t> in(data, size);
  check_decode(in);

  if (size == kRefDatagramSize) {
    // The same bytes with a correct CRC (and, by the first byte's low bits, the right
    // magic/version), so the checks behind the CRC see the fuzzer's mutations too.
    RefDatagramBytes fixed{};
    std::memcpy(fixed.data(), data, size);
    if ((data[0] & 1U) != 0U) std::memcpy(fixed.data(), "CMSR\x01\x00", 6);
    const std::uint32_t c = crc32(std::span<const std::uint8_t>(fixed.data(), kRefOffCrc));
    for (std::size_t i = 0; i < 4; ++i) fixed[kRefOffCrc + i] = static_cast<std::uint8_t>(c >> (8U * i));
    check_decode(fixed);
  }

  // encode -> decode: every field survives bit for bit, or the verdict says why not.
  cms::fuzz::Bytes b(data, size);
  RefDatagram d;
  d.flags = b.take<std::uint16_t>();
  d.sequence = b.take<std::uint32_t>();
  d.sender_time_ns = b.take<std::uint64_t>();
  for (int i = 0; i < kTask; ++i) d.r_d(i) = b.any_double();
  for (int i = 0; i < kTask; ++i) d.rd_dot(i) = b.any_double();
  RefDatagramBytes wire{};
  encode_datagram(d, wire);
  RefDatagram back;
  const DatagramError e = decode_datagram(wire, back);
  if ((d.flags & ~kRefKnownFlags) != 0U) {
    CMS_FUZZ_CHECK(e == DatagramError::UnknownFlags, "unknown flag bits are rejected as such");
  } else if (!d.r_d.allFinite() || !d.rd_dot.allFinite()) {
    CMS_FUZZ_CHECK(e == DatagramError::NonFinite, "a non-finite number is rejected as such");
  } else {
    CMS_FUZZ_CHECK(e == DatagramError::None, "an encoded datagram decodes");
    CMS_FUZZ_CHECK(back.flags == d.flags && back.sequence == d.sequence && back.sender_time_ns == d.sender_time_ns &&
                       same_bits(back.r_d, d.r_d) && same_bits(back.rd_dot, d.rd_dot),
                   "encode -> decode round trip is bit-exact");
  }

  // RFC 1982 order: never both ways; exactly one way unless equal or half-way apart.
  const std::uint32_t s1 = d.sequence;
  const auto s2 = static_cast<std::uint32_t>(d.sender_time_ns);
  const bool ab = seq_newer(s1, s2);
  const bool ba = seq_newer(s2, s1);
  CMS_FUZZ_CHECK(!(ab && ba), "seq_newer is antisymmetric");
  CMS_FUZZ_CHECK((ab || ba) == (s1 != s2 && s1 - s2 != 0x80000000U), "seq_newer orders all but equal and half-way");
  return 0;
}
