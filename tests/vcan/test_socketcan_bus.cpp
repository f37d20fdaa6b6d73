// SocketCanBus on a real vcan0 (run by tests/vcan/vcan-env.sh: the host's vcan0 or one inside
// User-Mode Linux), checked against can-utils' cansend and a raw socket of the test's own.
#include "alloc_counter.hpp"
#include "cms/hal/can/socketcan_bus.hpp"

#include <doctest/doctest.h>

#include <array>
#include <cerrno>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>

#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

using namespace cms::hal;

namespace {

constexpr const char* kIface = "vcan0";
constexpr std::int64_t kMs = 1'000'000;

// The independent end: a plain CAN_RAW socket without filters, as candump would open it.
class RawPeer {
 public:
  RawPeer() {
    fd_ = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK, CAN_RAW);
    REQUIRE_MESSAGE(fd_ >= 0, "raw peer socket: " << std::strerror(errno));
    sockaddr_can addr{};
    addr.can_family = AF_CAN;
    addr.can_ifindex = static_cast<int>(if_nametoindex(kIface));
    REQUIRE(addr.can_ifindex > 0);
    REQUIRE(::bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0);
  }
  ~RawPeer() { ::close(fd_); }
  RawPeer(const RawPeer&) = delete;
  RawPeer& operator=(const RawPeer&) = delete;

  //! Sends, waiting for room when the queue is full (a flood must not lose frames here).
  bool send(const can_frame& cf) {
    for (int tries = 0; tries < 1000; ++tries) {
      if (::write(fd_, &cf, sizeof cf) == static_cast<ssize_t>(sizeof cf)) return true;
      if (errno != ENOBUFS && errno != EAGAIN) return false;
      pollfd p{fd_, POLLOUT, 0};
      ::poll(&p, 1, 10);
    }
    return false;
  }
  bool receive(can_frame& cf, int timeout_ms) {
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, timeout_ms) != 1) return false;
    return ::read(fd_, &cf, sizeof cf) == static_cast<ssize_t>(sizeof cf);
  }

 private:
  int fd_ = -1;
};

void sh(const std::string& cmd) {
  INFO("command: " << cmd);
  REQUIRE(std::system(cmd.c_str()) == 0);
}

struct Opened {
  SteadyMonoClock clock;
  SocketCanBus bus{clock};
  std::array<char, 256> why{};
  Opened(const std::uint32_t* ids, std::size_t n) {
    const bool ok = bus.open(kIface, ids, n, why.data(), why.size());
    REQUIRE_MESSAGE(ok, why.data());
  }
  IoResult receive_within(CanFrame& f, std::int64_t dt_ns) {
    return bus.receive(f, clock.now_ns() + dt_ns);
  }
};

template <std::size_t N>
void check_frame(const CanFrame& f, std::uint32_t id, const std::array<std::uint8_t, N>& data) {
  CHECK(f.error == kCanErrNone);
  CHECK_FALSE(f.rtr);
  CHECK(f.id == id);
  REQUIRE(f.len == N);
  for (std::size_t i = 0; i < N; ++i) CHECK(f.data[i] == data[i]);
}

}  // namespace

TEST_CASE("the kernel has SocketCAN and vcan0 opens") {
  CHECK(kernel_has_socketcan());
  Opened o(nullptr, 0);
  CHECK(o.bus.is_open());
}

TEST_CASE("exactly the listed 11-bit data frames pass the receive filter") {
  const std::uint32_t ids[] = {0x181, 0x182, 0x701};
  Opened o(ids, 3);
  // Not ours: another ID, extended frames whose low 11 bits match, a remote request.
  sh("cansend vcan0 183#01 && cansend vcan0 00000181#02 && cansend vcan0 12345182#03 && "
     "cansend vcan0 181#R");
  sh("cansend vcan0 182#2700E8030000");  // TPDO1 of node 2: statusword 0x0027, 1000 counts
  sh("cansend vcan0 701#05");            // heartbeat of node 1: operational
  CanFrame f;
  REQUIRE(o.receive_within(f, 2000 * kMs) == IoResult::Ok);
  check_frame(f, 0x182, std::array<std::uint8_t, 6>{0x27, 0x00, 0xE8, 0x03, 0x00, 0x00});
  REQUIRE(o.receive_within(f, 2000 * kMs) == IoResult::Ok);
  check_frame(f, 0x701, std::array<std::uint8_t, 1>{0x05});
  CHECK(o.receive_within(f, 100 * kMs) == IoResult::WouldBlock);
  const CanBusStats s = o.bus.stats();
  CHECK(s.frames_received == 2);
  CHECK(s.error_frames == 0);
  CHECK(s.rx_dropped == 0);
}

TEST_CASE("without an ID list every 11-bit frame arrives, remote requests marked") {
  Opened o(nullptr, 0);
  sh("cansend vcan0 00000123#01 && cansend vcan0 7FF#R && cansend vcan0 000#0100");
  CanFrame f;
  REQUIRE(o.receive_within(f, 2000 * kMs) == IoResult::Ok);
  CHECK(f.id == 0x7FF);
  CHECK(f.rtr);
  CHECK(f.len == 0);
  REQUIRE(o.receive_within(f, 2000 * kMs) == IoResult::Ok);
  check_frame(f, 0x000, std::array<std::uint8_t, 2>{0x01, 0x00});  // NMT start all
  CHECK(o.receive_within(f, 100 * kMs) == IoResult::WouldBlock);
}

TEST_CASE("send() puts exactly the frame on the bus, and the sender does not hear itself") {
  const std::uint32_t ids[] = {0x201, 0x080};
  Opened o(ids, 2);
  RawPeer peer;
  CanFrame rpdo;  // RPDO1 of node 1: controlword 0x000F, target 1 000 000 counts
  rpdo.id = 0x201;
  rpdo.len = 6;
  rpdo.data = {0x0F, 0x00, 0x40, 0x42, 0x0F, 0x00, 0xEE, 0xEE};
  CanFrame sync;
  sync.id = 0x080;
  {
    cms::test::AllocScope no_heap;
    REQUIRE(o.bus.send(sync) == IoResult::Ok);
    REQUIRE(o.bus.send(rpdo) == IoResult::Ok);
    CHECK(no_heap.allocations() == 0);
  }
  can_frame cf{};
  REQUIRE(peer.receive(cf, 2000));
  CHECK(cf.can_id == 0x080U);
  CHECK(cf.len == 0);
  REQUIRE(peer.receive(cf, 2000));
  CHECK(cf.can_id == 0x201U);  // no EFF/RTR/ERR flag
  REQUIRE(cf.len == 6);
  const std::uint8_t want[6] = {0x0F, 0x00, 0x40, 0x42, 0x0F, 0x00};
  CHECK(std::memcmp(cf.data, want, 6) == 0);
  CanFrame f;
  CHECK(o.receive_within(f, 100 * kMs) == IoResult::WouldBlock);  // its own frames: not echoed

  CanFrame bad = rpdo;
  bad.id = 0x800;  // not an 11-bit ID
  CHECK(o.bus.send(bad) == IoResult::Error);
  bad = rpdo;
  bad.len = 9;
  CHECK(o.bus.send(bad) == IoResult::Error);
  CHECK_FALSE(peer.receive(cf, 100));
  const CanBusStats s = o.bus.stats();
  CHECK(s.frames_sent == 2);
  CHECK(s.tx_errors == 2);
  CHECK(s.tx_would_block == 0);
}

TEST_CASE("receive() waits until its deadline and no less, and wakes for a frame") {
  const std::uint32_t ids[] = {0x181};
  Opened o(ids, 1);
  CanFrame f;
  for (std::int64_t wait_ns : {20 * kMs, 150 * kMs}) {
    const std::int64_t t0 = o.clock.now_ns();
    const std::int64_t deadline = t0 + wait_ns;
    IoResult r;
    {
      cms::test::AllocScope no_heap;
      r = o.bus.receive(f, deadline);
      CHECK(no_heap.allocations() == 0);
    }
    const std::int64_t t1 = o.clock.now_ns();
    CHECK(r == IoResult::WouldBlock);
    CHECK(t1 >= deadline);
    CHECK(t1 - deadline < 200 * kMs);  // generous: User-Mode Linux timers are coarse
  }
  const std::int64_t t0 = o.clock.now_ns();
  CHECK(o.bus.receive(f, t0 - 1) == IoResult::WouldBlock);  // past deadline: a poll
  CHECK(o.clock.now_ns() - t0 < 50 * kMs);

  sh("(sleep 0.3; cansend vcan0 181#AA) >/dev/null 2>&1 &");
  const std::int64_t t2 = o.clock.now_ns();
  REQUIRE(o.bus.receive(f, t2 + 5000 * kMs) == IoResult::Ok);
  const std::int64_t waited = o.clock.now_ns() - t2;
  check_frame(f, 0x181, std::array<std::uint8_t, 1>{0xAA});
  CHECK(waited > 100 * kMs);
  CHECK(waited < 4000 * kMs);
}

TEST_CASE("open() failures say what was wrong and how to fix it") {
  SteadyMonoClock clock;
  SocketCanBus bus(clock);
  std::array<char, 256> why{};
  CHECK_FALSE(bus.open("vcan9", nullptr, 0, why.data(), why.size()));
  CHECK(std::string(why.data()) ==
        "cannot open CAN interface vcan9: No such device (is it up? `ip link set up vcan9`)");
  CHECK_FALSE(bus.is_open());

  CHECK_FALSE(bus.open("lo", nullptr, 0, why.data(), why.size()));
  CHECK(std::string(why.data()).find("interface lo is not a CAN interface") == 0);

  const std::uint32_t bad_ids[] = {0x181, 0x800};
  CHECK_FALSE(bus.open(kIface, bad_ids, 2, why.data(), why.size()));
  CHECK(std::string(why.data()) ==
        "receive ID 0x800 for vcan0 is not an 11-bit identifier (at most 0x7FF)");

  CHECK_FALSE(bus.open("a-name-longer-than-15", nullptr, 0, why.data(), why.size()));
  CHECK(std::string(why.data()).find("too long") != std::string::npos);

  // Not open: send/receive refuse instead of touching a closed descriptor.
  CanFrame f;
  CHECK(bus.send(f) == IoResult::Error);
  CHECK(bus.receive(f, 0) == IoResult::Error);
}

TEST_CASE("an interface that is down is named, and one going down mid-run is an Error") {
  // A second vcan of our own, so vcan0 stays up for everything else. Needs root (it has it
  // inside User-Mode Linux; a host run as a user skips this case).
  if (std::system("ip link add dev vcan1 type vcan 2>/dev/null") != 0) {
    MESSAGE("skipped: cannot create vcan1 (not root?)");
    return;
  }
  struct Cleanup {
    ~Cleanup() { (void)std::system("ip link del dev vcan1"); }
  } cleanup;
  SteadyMonoClock clock;
  SocketCanBus bus(clock);
  std::array<char, 256> why{};
  CHECK_FALSE(bus.open("vcan1", nullptr, 0, why.data(), why.size()));
  CHECK(std::string(why.data()) == "CAN interface vcan1 is down (`ip link set up vcan1`)");

  sh("ip link set up dev vcan1");
  REQUIRE_MESSAGE(bus.open("vcan1", nullptr, 0, why.data(), why.size()), why.data());
  CanFrame f;
  CHECK(bus.receive(f, clock.now_ns() + 20 * kMs) == IoResult::WouldBlock);
  sh("ip link set down dev vcan1");
  CHECK(bus.receive(f, clock.now_ns() + 1000 * kMs) == IoResult::Error);
  CHECK(bus.last_errno() == ENETDOWN);
  f.id = 0x080;
  CHECK(bus.send(f) == IoResult::Error);
  CHECK(bus.stats().tx_errors == 1);
}

TEST_CASE("frames the kernel drops on a full receive buffer are counted in rx_dropped") {
  const std::uint32_t ids[] = {0x181};
  Opened o(ids, 1);
  REQUIRE(o.bus.set_receive_buffer(1));  // the kernel rounds up to its minimum: a few frames
  RawPeer peer;
  constexpr std::uint32_t kFlood = 500;
  for (std::uint32_t i = 0; i < kFlood; ++i) {
    can_frame cf{};
    cf.can_id = 0x181;
    cf.len = 4;
    std::memcpy(cf.data, &i, 4);
    REQUIRE(peer.send(cf));
  }
  std::uint32_t received = 0;
  std::uint32_t last = 0;
  bool increasing = true;
  CanFrame f;
  {
    cms::test::AllocScope no_heap;
    while (o.receive_within(f, 300 * kMs) == IoResult::Ok) {
      std::uint32_t i = 0;
      std::memcpy(&i, f.data.data(), 4);
      if (received > 0 && i <= last) increasing = false;
      last = i;
      ++received;
    }
    CHECK(no_heap.allocations() == 0);
  }
  o.bus.refresh_stats();  // the drops after the last frame read are only in the kernel's counter
  const CanBusStats s = o.bus.stats();
  INFO("received " << received << ", dropped " << s.rx_dropped);
  CHECK(received > 0);
  CHECK(increasing);
  CHECK(s.rx_dropped > 0);
  CHECK(s.frames_received == received);
  CHECK(received + s.rx_dropped == kFlood);  // every frame either delivered or counted

  // The next frame carries the kernel's drop count (SO_RXQ_OVFL): the count stays exact.
  can_frame cf{};
  cf.can_id = 0x181;
  REQUIRE(peer.send(cf));
  REQUIRE(o.receive_within(f, 2000 * kMs) == IoResult::Ok);
  const CanBusStats s2 = o.bus.stats();
  CHECK(s2.rx_dropped == s.rx_dropped);
  CHECK(s2.frames_received + s2.rx_dropped == kFlood + 1);
}

TEST_CASE("error frames become error reports and counters") {
  const std::uint32_t ids[] = {0x181};
  Opened o(ids, 1);
  // Error frames as a CAN controller's driver raises them (cansend: 8 hex digits with
  // CAN_ERR_FLAG 0x20000000). Lost arbitration is not in the error mask: never delivered.
  sh("cansend vcan0 20000040#0000000000000000 && "  // bus-off
     "cansend vcan0 20000002#0000000000000000 && "  // lost arbitration
     "cansend vcan0 20000004#0004000000000000 && "  // controller: RX error warning
     "cansend vcan0 20000004#0040000000000000 && "  // controller: back to error active
     "cansend vcan0 20000001#0000000000000000 && "  // TX timeout
     "cansend vcan0 181#0102");
  CanFrame f;
  std::array<IoResult, 4> r{};
  std::array<CanFrame, 4> got{};
  {
    cms::test::AllocScope no_heap;
    for (std::size_t i = 0; i < got.size(); ++i) r[i] = o.receive_within(got[i], 2000 * kMs);
    CHECK(no_heap.allocations() == 0);
  }
  for (IoResult x : r) REQUIRE(x == IoResult::Ok);
  CHECK(got[0].error == kCanErrBusOff);
  CHECK(got[0].id == 0x40U);
  CHECK(got[0].len == 8);
  CHECK(got[1].error == kCanErrController);
  CHECK(got[1].data[1] == 0x04);
  CHECK(got[2].error == kCanErrTxTimeout);
  check_frame(got[3], 0x181, std::array<std::uint8_t, 2>{0x01, 0x02});
  CHECK(o.receive_within(f, 100 * kMs) == IoResult::WouldBlock);
  const CanBusStats s = o.bus.stats();
  CHECK(s.error_frames == 4);  // the recovery notice is counted, not reported
  CHECK(s.bus_off_events == 1);
  CHECK(s.controller_problems == 1);
  CHECK(s.tx_timeouts == 1);
  CHECK(s.frames_received == 1);
}
