// Fuzz target: the authenticated v2 datagram (docs/reference-stream.md) through a keyed
// StreamFilter: nothing unsigned is ever taken, and a signed one only within the rules.
#include "fuzz_support.hpp"

#include "rt/stream_filter.hpp"
#include "rt/udp_auth.hpp"

#include "cms/core/reference_datagram.hpp"

#include <cstring>
#include <span>

using namespace cms::app;
using namespace cms::core;

namespace {

constexpr std::int64_t kNow_ns = 1'800'000'000'000'000'000;
constexpr std::int64_t kSkew_ns = 500'000'000;

StreamKey fuzz_key() {
  StreamKey k;
  for (std::size_t i = 0; i < k.bytes.size(); ++i) k.bytes[i] = static_cast<std::uint8_t>(0xA0 + i);
  return k;
}

StreamSettings settings() {
  StreamSettings s;
  s.max_clock_skew_s = 0.5;
  return s;
}

bool in_window(std::uint64_t wall) {
  const auto now = static_cast<std::uint64_t>(kNow_ns);
  const auto skew = static_cast<std::uint64_t>(kSkew_ns);
  return wall > now ? wall - now <= skew : now - wall <= skew;
}

//! Feeds `bytes` to a fresh keyed filter and checks what the contract allows for the verdict.
FeedVerdict check_feed(std::span<const std::uint8_t> bytes, const StreamKey& key) {
  StreamFilter f(settings(), &key);
  const FeedVerdict v = f.feed(bytes.data(), bytes.size(), true, 0.0, kNow_ns);
  CMS_FUZZ_CHECK(f.counters().accepted + f.counters().dropped() == 1U, "each datagram is counted exactly once");
  if (v != FeedVerdict::Accepted) {
    CMS_FUZZ_CHECK(!f.cycle(0, 0.0).valid, "a refused first datagram gives no reference");
    return v;
  }
  CMS_FUZZ_CHECK(bytes.size() == kRefV2DatagramSize, "only 156-byte datagrams are taken under a key");
  const auto fixed = bytes.first<kRefV2DatagramSize>();
  CMS_FUZZ_CHECK(tag_valid(fixed, key), "only a valid tag is taken");
  RefDatagram d;
  std::uint64_t wall = 0;
  CMS_FUZZ_CHECK(decode_datagram_v2_body(bytes, d, wall) == DatagramError::None, "a taken datagram decodes");
  CMS_FUZZ_CHECK(in_window(wall), "a taken datagram's sender time is within the skew");
  const RefSample s = f.cycle(0, 0.0);
  CMS_FUZZ_CHECK(s.valid && s.r_d.allFinite() && s.rd_dot.allFinite(), "a taken sample is a finite reference");
  return v;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const StreamKey key = fuzz_key();
  // The bytes as they came: a forger without the key never gets one taken.
  check_feed(std::span<const std::uint8_t>(data, size), key);
  if (size < 8) return 0;

  // The same bytes signed with the key, so the checks behind the tag see the mutations;
  // the wall time is pulled near "now" by the first byte's low bit.
  RefDatagramV2Bytes signed_b{};
  std::memcpy(signed_b.data(), data, std::min(size, signed_b.size()));
  if ((data[0] & 1U) != 0U) {
    std::memcpy(signed_b.data(), "CMSR\x02\x00", 6);
    const auto wall = static_cast<std::uint64_t>(kNow_ns + (static_cast<std::int64_t>(data[1]) - 128) * 5'000'000);
    for (std::size_t i = 0; i < 8; ++i) signed_b[kRefV2OffWallTime + i] = static_cast<std::uint8_t>(wall >> (8U * i));
  }
  RefDatagram d;
  std::uint64_t wall = 0;
  const DatagramError body = decode_datagram_v2_body(signed_b, d, wall);
  if (body == DatagramError::None) {
    // Re-sign through the encoder so the tag is over exactly these fields.
    sign_datagram_v2(d, wall, key, signed_b);
    const FeedVerdict v = check_feed(signed_b, key);
    CMS_FUZZ_CHECK((v == FeedVerdict::Accepted) == in_window(wall), "a signed datagram is taken iff on time");

    // One byte changed after signing is never taken.
    const std::size_t at = data[2] % kRefV2DatagramSize;
    const auto flip = static_cast<std::uint8_t>(1U + data[3] % 255U);
    RefDatagramV2Bytes tampered = signed_b;
    tampered[at] = static_cast<std::uint8_t>(tampered[at] ^ flip);
    CMS_FUZZ_CHECK(check_feed(tampered, key) != FeedVerdict::Accepted, "a tampered datagram is refused");

    // Another key's signature is never taken.
    StreamKey other = key;
    other.bytes[data[4] % other.bytes.size()] ^= static_cast<std::uint8_t>(1U + data[5] % 255U);
    RefDatagramV2Bytes forged{};
    sign_datagram_v2(d, wall, other, forged);
    CMS_FUZZ_CHECK(check_feed(forged, key) == FeedVerdict::BadTag, "another key's tag is bad_tag");
  }
  return 0;
}
