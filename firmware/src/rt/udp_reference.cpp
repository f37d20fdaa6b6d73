// Linux UDP receiver of the reference stream. Arrival times come from the kernel
// (SO_TIMESTAMPNS, CLOCK_REALTIME): true spacing for drained bursts, and the v2 time check.
#include "rt/udp_reference.hpp"

#include "text_cat.hpp"

#include <algorithm>
#include <cerrno>
#include <optional>
#include <cstring>
#include <system_error>
#include <utility>

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

namespace cms::app {
namespace {

std::string errno_text(int err) { return std::system_category().message(err); }

std::string c_str_of(const std::array<char, 64>& a) {
  return std::string(a.data(), static_cast<std::size_t>(std::find(a.begin(), a.end(), '\0') - a.begin()));
}

std::int64_t realtime_ns() noexcept {
  timespec ts{};
  ::clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + static_cast<std::int64_t>(ts.tv_nsec);
}

}  // namespace

Outcome<std::unique_ptr<UdpReference>> UdpReference::open(const StreamSettings& s) {
  const std::string addr = c_str_of(s.bind_address).empty() ? std::string("127.0.0.1") : c_str_of(s.bind_address);
  const std::string where = cat(addr, ":", std::to_string(s.port));
  const auto failure = [&](const char* step, int err) {
    return fail(cat("cannot listen for the reference stream on UDP ", where, ": ", step, ": ", errno_text(err)));
  };

  sockaddr_in sa{};
  sa.sin_family = AF_INET;
  sa.sin_port = htons(s.port);
  if (::inet_pton(AF_INET, addr.c_str(), &sa.sin_addr) != 1) {
    return fail(cat("cannot listen for the reference stream on UDP ", where, ": '", addr,
                    "' is not an IPv4 address (expected e.g. 127.0.0.1)"));
  }
  // Anyone who can reach a non-loopback port could move the robot: only signed samples then.
  const std::string key_file(s.key_file.data(),
                             static_cast<std::size_t>(std::find(s.key_file.begin(), s.key_file.end(), '\0') -
                                                      s.key_file.begin()));
  const bool loopback = (ntohl(sa.sin_addr.s_addr) >> 24) == 127U;
  if (!loopback && key_file.empty()) {
    return fail(cat("reference stream on UDP ", where, ": ", addr,
                    " is not a loopback address, and an unauthenticated stream is accepted only on 127.0.0.0/8: "
                    "expected a key (--udp-key FILE or stream.key_file) or a 127.x.x.x address"));
  }
  std::optional<StreamKey> key;
  if (!key_file.empty()) {
    Outcome<StreamKey> loaded = load_stream_key(key_file);
    if (!loaded) return fail(cat("reference stream on UDP ", where, ": ", loaded.error()));
    key = loaded.value();
  }
  const std::string peer = c_str_of(s.allowed_peer);
  in_addr peer_addr{};
  if (!peer.empty() && ::inet_pton(AF_INET, peer.c_str(), &peer_addr) != 1) {
    return fail(cat("reference stream on UDP ", where, ": allowed peer '", peer,
                    "' is not an IPv4 address (expected e.g. 192.168.1.20)"));
  }

  const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd < 0) return failure("socket", errno);
  if (::bind(fd, reinterpret_cast<const sockaddr*>(&sa), sizeof sa) != 0) {
    const int err = errno;
    ::close(fd);
    return failure("bind", err);
  }
  // Best effort: without kernel timestamps the drain time stands in (coarser).
  const int on = 1;
  (void)::setsockopt(fd, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof on);

  sockaddr_in bound{};
  socklen_t blen = sizeof bound;
  if (::getsockname(fd, reinterpret_cast<sockaddr*>(&bound), &blen) != 0) {
    const int err = errno;
    ::close(fd);
    return failure("getsockname", err);
  }
  const std::uint16_t port = ntohs(bound.sin_port);
  return std::unique_ptr<UdpReference>(new UdpReference(fd, s, key ? &*key : nullptr, port, !peer.empty(),
                                                        peer_addr.s_addr, cat(addr, ":", std::to_string(port))));
}

UdpReference::UdpReference(int fd, const StreamSettings& s, const StreamKey* key, std::uint16_t port,
                           bool check_peer, std::uint32_t peer_be, std::string endpoint) noexcept
    : fd_(fd),
      filter_(s, key),
      port_(port),
      check_peer_(check_peer),
      peer_be_(peer_be),
      endpoint_(std::move(endpoint)),
      clock_origin_ns_(realtime_ns()) {}

UdpReference::~UdpReference() {
  if (fd_ >= 0) ::close(fd_);
}

void UdpReference::counters(ReferenceCounters& out) const noexcept {
  static_assert(kStreamCounterCount <= ReferenceCounters::kMax, "the summary table is too small");
  for (const NamedCount& c : named_counts(filter_.counters())) out.add(c.name, c.value);
}

RefSample UdpReference::next(std::uint64_t cycle, double t_s) noexcept {
  // Larger than a valid datagram, so truncation can never make a wrong size look right.
  alignas(8) std::uint8_t buf[core::kRefV2DatagramSize + 8];
  alignas(cmsghdr) std::uint8_t control[CMSG_SPACE(sizeof(timespec))];
  bool drained = false;
  for (int i = 0; i < kMaxDatagramsPerCycle; ++i) {
    sockaddr_in from{};
    iovec iov{buf, sizeof buf};
    msghdr msg{};
    msg.msg_name = &from;
    msg.msg_namelen = sizeof from;
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    msg.msg_control = control;
    msg.msg_controllen = sizeof control;
    // MSG_TRUNC: the return value is the datagram's real length, so oversize ones count as wrong size.
    const ssize_t n = ::recvmsg(fd_, &msg, MSG_DONTWAIT | MSG_TRUNC);
    if (n < 0) {
      const int err = errno;
      if (err == EINTR) continue;
      if (err != EAGAIN && err != EWOULDBLOCK) ++filter_.counters().recv_errors;
      drained = true;
      break;
    }
    std::int64_t arrival_ns = -1;
    for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
      if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_TIMESTAMPNS) {
        timespec ts{};
        std::memcpy(&ts, CMSG_DATA(c), sizeof ts);
        arrival_ns = static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + static_cast<std::int64_t>(ts.tv_nsec);
      }
    }
    if (arrival_ns < 0) arrival_ns = realtime_ns();
    const bool peer_ok = !check_peer_ || (msg.msg_namelen >= sizeof from && from.sin_family == AF_INET &&
                                          from.sin_addr.s_addr == peer_be_);
    const std::size_t len = std::min(static_cast<std::size_t>(n), sizeof buf);
    filter_.feed(buf, len, peer_ok, static_cast<double>(arrival_ns - clock_origin_ns_) * 1.0e-9, arrival_ns);
  }
  if (!drained) ++filter_.counters().drain_limited_cycles;
  return filter_.cycle(cycle, t_s);
}

}  // namespace cms::app
