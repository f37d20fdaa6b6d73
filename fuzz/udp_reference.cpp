// Fuzz target: the receiver of the live reference stream (StreamFilter, the socket-free
// core of UdpReference) fed arbitrary datagram sequences, arrival times and cycles.
#include "fuzz_support.hpp"

#include "rt/stream_filter.hpp"

#include "cms/core/reference_datagram.hpp"

#include <array>
#include <cmath>
#include <cstring>
#include <span>

using namespace cms::app;
using namespace cms::core;

namespace {

std::uint64_t total(const StreamCounters& c) { return c.accepted + c.dropped() + c.after_end; }

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  cms::fuzz::Bytes b(data, size);
  StreamSettings s;
  s.hold_after_missed_cycles = 1 + (b.byte() % 6);
  s.stream_timeout_s = 0.012 * (1 + (b.byte() % 64));
  s.start_timeout_s = 0.012 * (1 + (b.byte() % 64));
  StreamFilter f(s);

  constexpr double kTs = 0.012;
  std::uint64_t k = 0;
  double arrival_s = 0.0;
  std::uint32_t seq = 0;
  bool ever_accepted = false;
  bool was_final = false;
  int ops = 0;
  while (!b.empty() && ops++ < 512) {
    const std::uint8_t op = b.byte();
    const std::uint64_t before = total(f.counters());
    FeedVerdict v = FeedVerdict::Accepted;
    bool fed = false;
    // Arrival clock: mostly forward by a few ms, sometimes backward or NaN (a broken clock).
    const auto step = static_cast<std::int8_t>(b.byte());
    arrival_s = (op & 0x40U) != 0U ? arrival_s - 0.5e-3 * step : arrival_s + 0.5e-3 * std::abs(step);
    if ((op & 0xC0U) == 0xC0U) arrival_s = b.any_double();
    switch (op & 3U) {
      case 0: {  // raw bytes as they came off the wire
        std::size_t n = b.byte();
        const std::uint8_t* p = b.chunk(n);
        v = f.feed(p, n, (op & 4U) == 0U, arrival_s);
        fed = true;
        break;
      }
      case 1: {  // a well-formed datagram with fuzzer-chosen contents, sometimes damaged
        RefDatagram d;
        d.flags = (op & 8U) != 0U ? b.take<std::uint16_t>() : static_cast<std::uint16_t>(b.byte() & 1U);
        const auto dseq = static_cast<std::int8_t>(b.byte());
        seq = static_cast<std::uint32_t>(static_cast<std::int64_t>(seq) + dseq);
        if ((op & 0x10U) != 0U) seq = b.take<std::uint32_t>();
        d.sequence = seq;
        d.sender_time_ns = b.take<std::uint64_t>();
        for (int i = 0; i < kTask; ++i) d.r_d(i) = (op & 0x20U) != 0U ? b.any_double() : b.in_range(-4.0, 4.0);
        for (int i = 0; i < kTask; ++i) d.rd_dot(i) = (op & 0x20U) != 0U ? b.any_double() : b.in_range(-9.0, 9.0);
        RefDatagramBytes w{};
        encode_datagram(d, w);
        if ((op & 0x80U) != 0U && (op & 0x40U) == 0U) w[b.byte() % w.size()] ^= static_cast<std::uint8_t>(1U + b.byte());
        v = f.feed(w.data(), w.size(), (op & 4U) == 0U, arrival_s);
        fed = true;
        break;
      }
      case 2:
        v = f.feed(nullptr, 0, true, arrival_s);
        CMS_FUZZ_CHECK(v == FeedVerdict::WrongSize || v == FeedVerdict::AfterEnd, "no data is a wrong size");
        fed = true;
        break;
      default: {  // close a cycle
        const RefSample r = f.cycle(k, static_cast<double>(k) * kTs);
        ++k;
        const StreamState st = f.state();
        if (was_final) {
          CMS_FUZZ_CHECK(st == StreamState::TimedOut || st == StreamState::StartTimedOut, "timeouts are final");
        }
        was_final = st == StreamState::TimedOut || st == StreamState::StartTimedOut;
        if (r.valid) {
          CMS_FUZZ_CHECK(ever_accepted, "no valid reference before an accepted sample");
          CMS_FUZZ_CHECK(r.r_d.allFinite(), "a valid reference has a finite r_d");
          CMS_FUZZ_CHECK(r.rd_dot.allFinite(), "a valid reference has a finite rd_dot");
        } else {
          CMS_FUZZ_CHECK(st == StreamState::Waiting || st == StreamState::StartTimedOut,
                         "only waiting/start timeout give no reference");
        }
        if (st == StreamState::Holding || st == StreamState::TimedOut) {
          CMS_FUZZ_CHECK(r.rd_dot.isZero(0.0), "a held reference does not move");
        }
        break;
      }
    }
    if (fed) {
      const char* name = feed_verdict_name(v);
      CMS_FUZZ_CHECK(name != nullptr && name[0] != '\0' && std::strcmp(name, "unknown") != 0,
                     "every verdict has a reason name");
      CMS_FUZZ_CHECK(total(f.counters()) == before + 1, "each datagram is counted exactly once");
      if (v == FeedVerdict::Accepted) {
        ever_accepted = true;
        CMS_FUZZ_CHECK(!was_final, "nothing is accepted after a timeout");
      }
      if (was_final) CMS_FUZZ_CHECK(v == FeedVerdict::AfterEnd, "after a timeout every datagram is after_end");
    }
  }
  return 0;
}
