// End to end over loopback: `cms-ik run --udp --udp-key` fed by tools/send_reference.py --key
// with forged datagrams among the signed ones; each forgery is counted under its rule, never used.
#include "exit_codes.hpp"
#include "rt/udp_reference.hpp"

#include "log_table.hpp"
#include "temp_dir.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <string>
#include <thread>
#include <vector>

#include <sys/stat.h>
#include <sys/wait.h>

#ifndef CMS_IK_EXE
#error "CMS_IK_EXE (path of the built cms-ik) must be defined by the build"
#endif

namespace {

// The sender's paper-sec5 ramp: r0 + t * 0.25 m/s along R, one sample per 12 ms.
constexpr double kR0 = 1.7299960441884676;
constexpr double kZ0 = 3.7299875527655852;
constexpr double kStepR = 0.25 * 0.012;
constexpr double kSendS = 0.6;  // short: the suite shares two cores

int run_shell(const std::string& cmd) {
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::uint16_t free_port() {
  cms::app::StreamSettings s;
  auto r = cms::app::UdpReference::open(s);
  REQUIRE(static_cast<bool>(r));
  return r.value()->port();
}

void write_key(const std::filesystem::path& p, const std::string& hex, mode_t mode) {
  std::ofstream(p) << hex << "\n";
  ::chmod(p.c_str(), mode);
}

//! The number after "NAME": inside the object that follows `section` in a JSON text; max if absent.
std::uint64_t count_in(const std::string& json, const std::string& section, const std::string& name) {
  const std::size_t at0 = json.find("\"" + section + "\"");
  if (at0 == std::string::npos) return std::numeric_limits<std::uint64_t>::max();
  const std::size_t at = json.find("\"" + name + "\": ", at0);
  if (at == std::string::npos) return std::numeric_limits<std::uint64_t>::max();
  return std::strtoull(json.c_str() + at + name.size() + 4, nullptr, 10);
}

const std::vector<std::string> kCounters = {"accepted",   "wrong_size", "bad_magic",   "bad_version",
                                            "unknown_flags", "bad_crc", "non_finite",  "stale_sequence",
                                            "bad_tag",    "stale_time", "future_time", "version_not_allowed"};

struct RunResult {
  int code = -1;
  std::string summary, report, err;
  cms::test::LogTable log;
};

//! One keyed run: the sender signs with key.hex and adds `forge` kinds after every Nth datagram.
RunResult stream_with_forgeries(const std::string& forge, int every = 2) {
  cms::test::TempDir dir("udp-auth");
  const std::string key = "00112233445566778899aabbccddeeff00112233445566778899aabbccddeeff";
  write_key(dir.file("key.hex"), key, 0600);
  const std::string port = std::to_string(free_port());
  const std::string cd = "cd '" + dir.path().string() + "' && ";
  const std::string run = cd + "'" + CMS_IK_EXE + "' run --drive sim --udp 127.0.0.1:" + port +
                          " --udp-key key.hex --max-overruns 1000000 --log log.csv --summary summary.json --quiet"
                          " > out.txt 2> err.txt";
  RunResult o;
  std::thread runner([&] { o.code = run_shell(run); });
  const int sent = run_shell(cd + "python3 '" + CMS_SOURCE_DIR + "/tools/send_reference.py' --quiet --port " + port +
                             " --key key.hex --duration " + std::to_string(kSendS) +
                             " --wait-receiver 20 --report report.json" +
                             (forge.empty() ? std::string() : " --forge " + forge + " --forge-every " +
                                                                   std::to_string(every)));
  runner.join();
  CHECK(sent == 0);
  o.summary = cms::test::read_file(dir.file("summary.json"));
  o.report = cms::test::read_file(dir.file("report.json"));
  o.err = cms::test::read_file(dir.file("err.txt"));
  o.log = cms::test::LogTable::parse(cms::test::read_file(dir.file("log.csv")));
  return o;
}

//! Every counter as the sender expects, every signed sample taken, r_d only ever a signed sample.
void check_run(const RunResult& o, const std::string& counter, std::uint64_t at_least) {
  CHECK(o.code == cms::app::kExitStreamTimeout);
  CAPTURE(o.err);
  for (const std::string& c : kCounters) {
    CAPTURE(c);
    CHECK(count_in(o.summary, "counters", c) == count_in(o.report, "expect", c));
  }
  if (!counter.empty()) CHECK(count_in(o.summary, "counters", counter) >= at_least);
  CHECK(count_in(o.summary, "counters", "accepted") == count_in(o.report, "sent", "valid"));
  CHECK(count_in(o.summary, "counters", "accepted") > 20U);

  // Forgeries carry R and z 5 m off (tampered ones a flipped bit): any of them in r_d would show.
  const auto& state = o.log.col("ref_state");
  const auto& R = o.log.col("rd_R_m");
  std::size_t used = 0;
  for (std::size_t k = 0; k < o.log.rows(); ++k) {
    if (state[k] == 0.0) continue;  // waiting: r_d not set
    ++used;
    const double steps = (R[k] - kR0) / kStepR;
    CAPTURE(k);
    CHECK(std::fabs(steps - std::round(steps)) < 1e-6);
    CHECK(R[k] <= kR0 + 0.25 * kSendS + kStepR);
    CHECK(o.log.col("rd_z_m")[k] == kZ0);
    CHECK(o.log.col("rd_alpha_rad")[k] == 0.0);
    CHECK(o.log.col("rd_roll_rad")[k] == 0.0);
    CHECK(o.log.col("rd_yaw_rad")[k] == 0.0);
    CHECK(std::fabs(o.log.col("rd_pitch_rad")[k]) < 1e-15);
  }
  CHECK(used > 20U);
}

}  // namespace

TEST_CASE("signed stream: a wrong key's datagrams are bad_tag, never used") {
  check_run(stream_with_forgeries("wrong_key"), "bad_tag", 5);
}

TEST_CASE("signed stream: a datagram with one byte changed after signing is bad_tag") {
  check_run(stream_with_forgeries("tampered"), "bad_tag", 5);
}

TEST_CASE("signed stream: a replayed datagram is stale_sequence") {
  check_run(stream_with_forgeries("replay"), "stale_sequence", 5);
}

TEST_CASE("signed stream: a sender time 5 s behind is stale_time") {
  check_run(stream_with_forgeries("stale_time"), "stale_time", 5);
}

TEST_CASE("signed stream: a sender time 5 s ahead is future_time") {
  check_run(stream_with_forgeries("future_time"), "future_time", 5);
}

TEST_CASE("signed stream: version 1 datagrams under a key are version_not_allowed") {
  check_run(stream_with_forgeries("v1"), "version_not_allowed", 5);
}

TEST_CASE("signed stream: an unsigned (zero-tag) v2 datagram is bad_tag") {
  check_run(stream_with_forgeries("unsigned"), "bad_tag", 5);
}

TEST_CASE("signed stream: a v2 datagram one byte short or long is wrong_size") {
  check_run(stream_with_forgeries("wrong_length"), "wrong_size", 5);
}

TEST_CASE("signed stream mixed with every forgery: none reaches r_d, every signed sample is taken") {
  const RunResult o =
      stream_with_forgeries("wrong_key,tampered,unsigned,replay,stale_time,future_time,v1,wrong_length", 1);
  check_run(o, "", 0);
  for (const char* c :
       {"bad_tag", "stale_sequence", "stale_time", "future_time", "version_not_allowed", "wrong_size"}) {
    CAPTURE(c);
    CHECK(count_in(o.summary, "counters", c) >= 3U);
  }
}

TEST_CASE("a key file readable by group or others is refused: exit 2, one line naming file and mode") {
  cms::test::TempDir dir("udp-auth");
  write_key(dir.file("key.hex"), std::string(64, 'a'), 0640);
  const std::string cd = "cd '" + dir.path().string() + "' && '" + CMS_IK_EXE + "' run --drive sim ";
  CHECK(run_shell(cd + "--udp 127.0.0.1:" + std::to_string(free_port()) +
                  " --udp-key key.hex --log log.csv --summary s.json 2> err.txt") == cms::app::kExitUsage);
  const std::string err = cms::test::read_file(dir.file("err.txt"));
  CHECK(err.find("key.hex") != std::string::npos);
  CHECK(err.find("0640") != std::string::npos);
  CHECK(err.find('\n') == err.size() - 1);
  CHECK_FALSE(std::filesystem::exists(dir.file("log.csv")));

  write_key(dir.file("short.hex"), std::string(62, 'a'), 0600);
  CHECK(run_shell(cd + "--udp 127.0.0.1:" + std::to_string(free_port()) + " --udp-key short.hex 2> err.txt") ==
        cms::app::kExitUsage);
  CHECK(cms::test::read_file(dir.file("err.txt")).find("64 hex digits") != std::string::npos);
}

TEST_CASE("binding --udp outside 127.0.0.0/8 without a key is refused: exit 2") {
  cms::test::TempDir dir("udp-auth");
  const std::string cd = "cd '" + dir.path().string() + "' && '" + CMS_IK_EXE + "' run --drive sim ";
  CHECK(run_shell(cd + "--udp 0.0.0.0:" + std::to_string(free_port()) + " --log log.csv 2> err.txt") ==
        cms::app::kExitUsage);
  const std::string err = cms::test::read_file(dir.file("err.txt"));
  CHECK(err.find("0.0.0.0") != std::string::npos);
  CHECK(err.find("--udp-key") != std::string::npos);
  CHECK_FALSE(std::filesystem::exists(dir.file("log.csv")));
}
