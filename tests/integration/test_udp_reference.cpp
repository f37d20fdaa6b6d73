// UdpReference over real loopback UDP, in process: a sender thread streams valid and
// bad datagrams, tools/send_reference.py streams paper-sec5; counts are checked, not times.
#include "rt/udp_endpoint.hpp"
#include "rt/udp_reference.hpp"

#include "alloc_counter.hpp"

#include "cms/core/kinematics.hpp"
#include "cms/core/reference_datagram.hpp"

#include <doctest/doctest.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <limits>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

using cms::app::RefSample;
using cms::app::StreamSettings;
using cms::app::StreamState;
using cms::app::UdpReference;
using cms::core::RefDatagram;
using cms::core::RefDatagramBytes;

namespace {

constexpr double kTs = 0.012;

//! Settings whose timeouts cannot fire however slowly the test machine runs.
StreamSettings patient() {
  StreamSettings s;
  s.port = 0;  // ephemeral: tests run in parallel
  s.stream_timeout_s = 1.0e6;
  s.start_timeout_s = 1.0e6;
  return s;
}

std::unique_ptr<UdpReference> open_or_fail(const StreamSettings& s) {
  auto r = UdpReference::open(s);
  REQUIRE_MESSAGE(static_cast<bool>(r), (r ? std::string() : r.error()));
  return std::move(r).value();
}

RefDatagramBytes dgram(std::uint32_t seq, double R, bool with_velocity = true) {
  RefDatagram d;
  d.flags = with_velocity ? cms::core::kRefFlagVelocity : 0;
  d.sequence = seq;
  d.r_d << R, 0.0, 3.7, 0.0, 0.0, 0.0;
  d.rd_dot << 0.25, 0.0, 0.0, 0.0, 0.0, 0.0;
  RefDatagramBytes b{};
  cms::core::encode_datagram(d, b);
  return b;
}

void reseal(RefDatagramBytes& b) {
  const std::uint32_t c = cms::core::crc32(std::span<const std::uint8_t>(b.data(), 116));
  for (std::size_t i = 0; i < 4; ++i) b[116 + i] = static_cast<std::uint8_t>(c >> (8U * i));
}

//! A UDP socket bound to a loopback source address, sending to 127.0.0.1:port.
class Sender {
 public:
  Sender(std::uint16_t port, const char* from = "127.0.0.1") {
    fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_in src{};
    src.sin_family = AF_INET;
    ::inet_pton(AF_INET, from, &src.sin_addr);
    bound_ = fd_ >= 0 && ::bind(fd_, reinterpret_cast<const sockaddr*>(&src), sizeof src) == 0;
    to_.sin_family = AF_INET;
    to_.sin_port = htons(port);
    ::inet_pton(AF_INET, "127.0.0.1", &to_.sin_addr);
  }
  ~Sender() {
    if (fd_ >= 0) ::close(fd_);
  }
  Sender(const Sender&) = delete;
  Sender& operator=(const Sender&) = delete;
  bool ok() const { return bound_; }
  void send(const void* p, std::size_t n) const {
    ::sendto(fd_, p, n, 0, reinterpret_cast<const sockaddr*>(&to_), sizeof to_);
  }
  void send(const RefDatagramBytes& b) const { send(b.data(), b.size()); }

 private:
  int fd_ = -1;
  bool bound_ = false;
  sockaddr_in to_{};
};

//! Polls next() every millisecond until `done()` or the iteration cap; returns the cycles run.
template <class Done>
std::uint64_t poll(UdpReference& ref, std::uint64_t& k, Done done, int cap = 20000) {
  for (int i = 0; i < cap && !done(); ++i) {
    (void)ref.next(k, static_cast<double>(k) * kTs);
    ++k;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  return k;
}

int run_shell(const std::string& cmd) {
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

const std::string kSender = std::string("python3 '") + CMS_SOURCE_DIR + "/tools/send_reference.py'";

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

//! The number after "NAME": in the report's "expect" object ("sent" for "garbage"); max if absent.
std::uint64_t report_count(const std::string& report, const std::string& name) {
  constexpr std::uint64_t kAbsent = std::numeric_limits<std::uint64_t>::max();
  const std::size_t section = report.find(name == "garbage" ? "\"sent\"" : "\"expect\"");
  if (section == std::string::npos) return kAbsent;
  const std::size_t at = report.find(std::string("\"") + name + "\": ", section);
  if (at == std::string::npos) return kAbsent;
  return std::strtoull(report.c_str() + at + name.size() + 4, nullptr, 10);
}

}  // namespace

TEST_CASE("open: binds 127.0.0.1 by default, and failures name address, port and errno text") {
  auto ref = open_or_fail(patient());
  CHECK(ref->port() != 0);
  CHECK(ref->endpoint() == "127.0.0.1:" + std::to_string(ref->port()));

  StreamSettings same = patient();
  same.port = ref->port();
  auto clash = UdpReference::open(same);
  REQUIRE_FALSE(static_cast<bool>(clash));
  CHECK(clash.error().find("127.0.0.1:" + std::to_string(ref->port())) != std::string::npos);
  CHECK(clash.error().find("bind") != std::string::npos);
  CHECK(clash.error().find(std::strerror(EADDRINUSE)) != std::string::npos);

  StreamSettings bad_peer = patient();
  std::strcpy(bad_peer.allowed_peer.data(), "not-an-ip");
  auto r = UdpReference::open(bad_peer);
  REQUIRE_FALSE(static_cast<bool>(r));
  CHECK(r.error().find("not-an-ip") != std::string::npos);
}

TEST_CASE("next() never blocks: nothing pending keeps Waiting and returns at once") {
  auto ref = open_or_fail(patient());
  for (std::uint64_t k = 0; k < 1000; ++k) {  // would hang here if recv blocked
    CHECK_FALSE(ref->next(k, static_cast<double>(k) * kTs).valid);
  }
  CHECK(ref->state() == StreamState::Waiting);
  CHECK(ref->stream_counters().recv_errors == 0U);
}

TEST_CASE("a sender thread's valid stream is followed and each bad packet is counted under its reason") {
  StreamSettings s = patient();
  std::strcpy(s.allowed_peer.data(), "127.0.0.1");
  auto ref = open_or_fail(s);
  const std::uint16_t port = ref->port();
  constexpr int kValid = 40;
  std::atomic<bool> done{false};
  bool stranger_ok = false;

  std::thread sender([&] {
    const Sender tx(port);
    const Sender stranger(port, "127.0.0.2");  // loopback too, but not the allowed peer
    stranger_ok = stranger.ok();
    const auto pace = [] { std::this_thread::sleep_for(std::chrono::milliseconds(2)); };
    for (int i = 1; i <= kValid / 2; ++i, pace()) tx.send(dgram(static_cast<std::uint32_t>(i), 1.0 + 0.01 * i));
    // Bad packets all carry R = 99 and a fresh sequence: if one got through, it would show.
    const RefDatagramBytes good = dgram(1000, 99.0);
    tx.send(good.data(), 60);  // wrong size: short
    std::vector<std::uint8_t> big(1000, 0xAB);
    std::memcpy(big.data(), good.data(), good.size());
    tx.send(big.data(), big.size());  // wrong size: longer than the receive buffer
    tx.send(big.data(), 0);           // wrong size: empty
    RefDatagramBytes b = good;
    b[3] = 'X';
    reseal(b);
    tx.send(b);  // magic
    b = good;
    b[4] = 2;
    reseal(b);
    tx.send(b);  // version
    b = good;
    b[6] = 0x81;
    reseal(b);
    tx.send(b);  // unknown flags
    b = good;
    b[25] = static_cast<std::uint8_t>(b[25] ^ 0x04U);
    tx.send(b);  // CRC
    tx.send(dgram(1000, std::numeric_limits<double>::infinity()));  // non-finite
    tx.send(dgram(5, 99.0));                                        // stale (replay)
    tx.send(dgram(static_cast<std::uint32_t>(kValid / 2), 99.0));    // duplicate of the last one
    if (stranger_ok) stranger.send(good);                           // peer
    pace();
    for (int i = kValid / 2 + 1; i <= kValid; ++i, pace()) {
      tx.send(dgram(static_cast<std::uint32_t>(i), 1.0 + 0.01 * i));
    }
    done = true;
  });

  std::uint64_t k = 0;
  double last_R = 0.0;
  bool monotone = true;
  bool never_99 = true;
  const auto& c = ref->stream_counters();
  for (int i = 0; i < 20000 && !(done && c.accepted == kValid); ++i) {
    const RefSample out = ref->next(k, static_cast<double>(k) * kTs);
    ++k;
    if (out.valid) {
      monotone = monotone && out.r_d(0) >= last_R;
      never_99 = never_99 && out.r_d(0) < 90.0;
      last_R = out.r_d(0);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  sender.join();
  (void)ref->next(k, static_cast<double>(k) * kTs);  // anything still queued

  CHECK(monotone);
  CHECK(never_99);
  CHECK(last_R == doctest::Approx(1.0 + 0.01 * kValid));
  // Streaming, or Holding when the sender's last pause outlasted three polls.
  CHECK((ref->state() == StreamState::Streaming || ref->state() == StreamState::Holding));
  CHECK(c.accepted == static_cast<std::uint64_t>(kValid));
  CHECK(c.wrong_size == 3U);
  CHECK(c.bad_magic == 1U);
  CHECK(c.bad_version == 1U);
  CHECK(c.unknown_flags == 1U);
  CHECK(c.bad_crc == 1U);
  CHECK(c.non_finite == 1U);
  CHECK(c.stale_sequence == 2U);
  if (stranger_ok) {
    CHECK(c.peer_not_allowed == 1U);
  } else {
    MESSAGE("127.0.0.2 not bindable here: peer filtering is covered by the unit tests only");
  }
  CHECK(c.recv_errors == 0U);

  // The summary hook reports the same numbers under the same names.
  cms::app::ReferenceCounters table;
  ref->counters(table);
  CHECK(table.count == cms::app::kStreamCounterCount);
  bool found = false;
  for (std::size_t i = 0; i < table.count; ++i) {
    if (std::string(table.names[i]) == "bad_crc") found = table.values[i] == 1U;
  }
  CHECK(found);
}

TEST_CASE("next() does not allocate, with datagrams good and bad pending or none") {
  auto ref = open_or_fail(patient());
  const Sender tx(ref->port());
  for (std::uint32_t i = 1; i <= 20; ++i) tx.send(dgram(i, 1.0 + i));
  RefDatagramBytes bad = dgram(21, 5.0);
  bad[40] = static_cast<std::uint8_t>(bad[40] ^ 1U);
  tx.send(bad);
  tx.send(bad.data(), 7);
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  cms::test::AllocScope scope;
  for (std::uint64_t k = 0; k < 10; ++k) (void)ref->next(k, static_cast<double>(k) * kTs);
  CHECK(scope.allocations() == 0U);
  CHECK(ref->stream_counters().accepted == 20U);
  CHECK(ref->stream_counters().dropped() == 2U);
}

TEST_CASE("a flood is drained at most kMaxDatagramsPerCycle per cycle; the rest waits") {
  auto ref = open_or_fail(patient());
  const Sender tx(ref->port());
  // 100 small datagrams fit the default receive buffer with room to spare.
  for (std::uint32_t i = 1; i <= 100; ++i) tx.send(dgram(i, 1.0 + i));
  std::this_thread::sleep_for(std::chrono::milliseconds(50));  // let loopback deliver all
  RefSample out = ref->next(0, 0.0);
  CHECK(ref->stream_counters().accepted == static_cast<std::uint64_t>(UdpReference::kMaxDatagramsPerCycle));
  CHECK(ref->stream_counters().drain_limited_cycles == 1U);
  CHECK(out.r_d(0) == 1.0 + UdpReference::kMaxDatagramsPerCycle);
  out = ref->next(1, kTs);
  CHECK(ref->stream_counters().accepted == 100U);
  CHECK(ref->stream_counters().drain_limited_cycles == 1U);
  CHECK(out.r_d(0) == 101.0);
}

TEST_CASE("without velocity fields, rd_dot uses the kernel arrival times of datagrams drained together") {
  auto ref = open_or_fail(patient());
  const Sender tx(ref->port());
  // 5 mm steps at least 20 ms apart: the true rate is at most 0.25 m/s. Were the
  // drain time used instead, all three would share one time and give no slope.
  for (std::uint32_t i = 0; i < 3; ++i) {
    tx.send(dgram(i, 1.0 + 0.005 * i, false));
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  const RefSample out = ref->next(0, 0.0);
  REQUIRE(ref->stream_counters().accepted == 3U);
  CHECK(out.rd_dot(0) > 0.005);  // dt < 1 s
  CHECK(out.rd_dot(0) <= 0.25);  // dt >= 20 ms
}

TEST_CASE("stream timeout over the socket: TimedOut after stream_timeout_s of silence") {
  StreamSettings s = patient();
  s.stream_timeout_s = 0.5;
  auto ref = open_or_fail(s);
  const Sender tx(ref->port());
  tx.send(dgram(1, 2.0));
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  std::uint64_t k = 0;
  for (; k < 100 && ref->state() != StreamState::TimedOut; ++k) (void)ref->next(k, static_cast<double>(k) * kTs);
  CHECK(ref->state() == StreamState::TimedOut);
  CHECK(k == 43);  // cycle 0 takes the sample; cycle 42 is 0.504 s later
}

TEST_CASE("parse_udp_endpoint: PORT, ADDR:PORT, and clear messages") {
  using cms::app::parse_udp_endpoint;
  const StreamSettings base;
  auto r = parse_udp_endpoint("5005", base);
  REQUIRE(static_cast<bool>(r));
  CHECK(r.value().port == 5005);
  CHECK(std::string(r.value().bind_address.data()) == "127.0.0.1");
  r = parse_udp_endpoint("127.0.0.1:65535", base);
  REQUIRE(static_cast<bool>(r));
  CHECK(r.value().port == 65535);
  r = parse_udp_endpoint("0.0.0.0:6000", base);
  REQUIRE(static_cast<bool>(r));
  CHECK(std::string(r.value().bind_address.data()) == "0.0.0.0");
  CHECK(r.value().stream_timeout_s == base.stream_timeout_s);  // the rest is kept

  for (const char* bad : {"", "0", "65536", "-1", "+5", "5005 ", "50a", "127.0.0.1:", "127.0.0.1:99999", "1234567"}) {
    CAPTURE(bad);
    auto e = parse_udp_endpoint(bad, base);
    REQUIRE_FALSE(static_cast<bool>(e));
    CHECK(e.error().find("bad port") != std::string::npos);
    CHECK(e.error().find("1..65535") != std::string::npos);
  }
  for (const char* bad : {"localhost:5005", "127.0.0:5005", "256.0.0.1:5005", ":5005", "::1:5005", " 127.0.0.1:5005"}) {
    CAPTURE(bad);
    auto e = parse_udp_endpoint(bad, base);
    REQUIRE_FALSE(static_cast<bool>(e));
    CHECK(e.error().find("bad address") != std::string::npos);
    CHECK(e.error().rfind("--udp '", 0) == 0);
  }
  auto p = cms::app::parse_udp_peer("127.0.0.1", base);
  REQUIRE(static_cast<bool>(p));
  CHECK(std::string(p.value().allowed_peer.data()) == "127.0.0.1");
  CHECK_FALSE(static_cast<bool>(cms::app::parse_udp_peer("peer.example", base)));
}

TEST_CASE("tools/send_reference.py --help exits 0") {
  CHECK(run_shell(kSender + " --help > /dev/null") == 0);
  CHECK(run_shell(kSender + " --port 0 2> /dev/null") == 2);  // argparse's usage error
}

TEST_CASE("tools/send_reference.py streams paper-sec5 from r(q0), and its fault modes hit the right counters") {
  const cms::core::Vec6 r0 =
      cms::core::task_value(cms::core::paper_default().robot, cms::core::paper_q0());
  SUBCASE("clean stream") {
    auto ref = open_or_fail(patient());
    std::atomic<int> code{-1};
    std::thread tx([&] { code = run_shell(kSender + " --quiet --duration 0.5 --port " + std::to_string(ref->port())); });
    std::uint64_t k = 0;
    RefSample first;
    RefSample streaming;  // the last one taken while samples were fresh
    for (int i = 0; i < 20000 && code == -1; ++i, ++k) {
      const RefSample out = ref->next(k, static_cast<double>(k) * kTs);
      if (!first.valid && out.valid) first = out;
      if (ref->state() == StreamState::Streaming) streaming = out;
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    tx.join();
    const RefSample out = ref->next(k, static_cast<double>(k) * kTs);
    CHECK(code == 0);
    CHECK(ref->stream_counters().accepted == 42U);  // t = 0, 12 ms, ..., 492 ms
    CHECK(ref->stream_counters().dropped() == 0U);
    REQUIRE(first.valid);
    // The script's hard-coded r(q0) is the core's, digit for digit.
    for (int i = 1; i < 6; ++i) CHECK(out.r_d(i) == r0(i));
    CHECK(out.r_d(0) == doctest::Approx(r0(0) + 0.25 * 41 * kTs).epsilon(1e-12));
    CHECK(streaming.rd_dot(0) == 0.25);
    CHECK(streaming.rd_dot.tail<5>().isZero());
    CHECK(first.r_d(0) <= out.r_d(0));
  }
  SUBCASE("faults, started just before the sequence wrap") {
    auto ref = open_or_fail(patient());
    std::atomic<int> code{-1};
    std::thread tx([&] {
      code = run_shell(kSender + " --quiet --duration 0.5 --start-seq 4294967280 --corrupt-crc 5 --garbage 7 "
                                 "--replay-old 9 --port " + std::to_string(ref->port()));
    });
    std::uint64_t k = 0;
    poll(*ref, k, [&] { return code != -1; });
    tx.join();
    (void)ref->next(k, static_cast<double>(k) * kTs);
    const auto& c = ref->stream_counters();
    CHECK(code == 0);
    CHECK(c.bad_crc == 8U);                      // datagrams 5, 10, ..., 40 of 42
    CHECK(c.wrong_size + c.bad_magic == 6U);     // junk after datagrams 7, 14, ..., 42
    CHECK(c.stale_sequence == 3U);               // replays after 18, 27, 36
    CHECK(c.accepted == 34U);                    // across the wrap: 42 - 8
  }
  SUBCASE("--garbage-rate: every malformed kind lands in its own counter, as --report says") {
    auto ref = open_or_fail(patient());
    const std::string report = std::string(std::getenv("TMPDIR") != nullptr ? std::getenv("TMPDIR") : "/tmp") +
                               "/send_reference_report_" + std::to_string(::getpid()) + ".json";
    std::atomic<int> code{-1};
    std::thread tx([&] {
      code = run_shell(kSender + " --quiet --duration 0.5 --garbage-rate 700 --wait-receiver 5 --report '" + report +
                       "' --port " + std::to_string(ref->port()));
    });
    std::uint64_t k = 0;
    poll(*ref, k, [&] { return code != -1; });
    tx.join();
    (void)ref->next(k, static_cast<double>(k) * kTs);
    REQUIRE(code == 0);
    const std::string text = read_text(report);
    std::remove(report.c_str());
    const auto& c = ref->stream_counters();
    CHECK(c.accepted == 42U);  // the valid ones, unaffected
    CHECK(report_count(text, "accepted") == c.accepted);
    CHECK(report_count(text, "wrong_size") == c.wrong_size);
    CHECK(report_count(text, "bad_magic") == c.bad_magic);
    CHECK(report_count(text, "bad_version") == c.bad_version);
    CHECK(report_count(text, "unknown_flags") == c.unknown_flags);
    CHECK(report_count(text, "bad_crc") == c.bad_crc);
    CHECK(report_count(text, "non_finite") == c.non_finite);
    CHECK(report_count(text, "stale_sequence") == c.stale_sequence);
    // About 345 at 700/s before the last valid one at 0.492 s, each dropped, a seventh per kind.
    CHECK(c.dropped() == report_count(text, "garbage"));
    CHECK(c.dropped() >= 340U);
    for (const std::uint64_t n : {c.bad_version, c.unknown_flags, c.bad_crc, c.non_finite}) CHECK(n >= 45U);
    CHECK(c.bad_magic >= 45U);
    CHECK(c.wrong_size >= 90U);  // the random lengths and the wrong sizes
    CHECK(c.stale_sequence == 0U);
  }
}

TEST_CASE("tools/send_reference.py --wait-receiver gives up with exit 3 when nobody listens") {
  std::uint16_t port = 0;
  {
    auto ref = open_or_fail(patient());
    port = ref->port();
  }  // closed again: nobody is bound to it now
  CHECK(run_shell(kSender + " --quiet --duration 0.1 --wait-receiver 0.3 --port " + std::to_string(port) +
                  " 2> /dev/null") == 3);
}

TEST_CASE("open: outside 127.0.0.0/8 only with a key; a key makes the stream v2-only") {
  StreamSettings any = patient();
  std::strcpy(any.bind_address.data(), "0.0.0.0");
  auto refused = UdpReference::open(any);
  REQUIRE_FALSE(static_cast<bool>(refused));
  CHECK(refused.error().find("0.0.0.0") != std::string::npos);
  CHECK(refused.error().find("key") != std::string::npos);

  StreamSettings other_loopback = patient();
  std::strcpy(other_loopback.bind_address.data(), "127.0.0.2");
  auto ok = open_or_fail(other_loopback);
  CHECK_FALSE(ok->filter().authenticated());

  const std::string key_path =
      std::string(CMS_BINARY_DIR) + "/udp-reference-test-" + std::to_string(::getpid()) + ".key";
  {
    std::FILE* f = std::fopen(key_path.c_str(), "w");
    REQUIRE(f != nullptr);
    std::fputs("0123456789abcdef0123456789abcdef0123456789abcdef0123456789abcdef\n", f);
    std::fclose(f);
  }
  ::chmod(key_path.c_str(), 0600);
  StreamSettings keyed = any;
  std::strcpy(keyed.key_file.data(), key_path.c_str());
  auto ref = open_or_fail(keyed);
  CHECK(ref->filter().authenticated());
  ::chmod(key_path.c_str(), 0644);
  auto loose = UdpReference::open(keyed);
  REQUIRE_FALSE(static_cast<bool>(loose));
  CHECK(loose.error().find("0644") != std::string::npos);
  std::remove(key_path.c_str());
}
