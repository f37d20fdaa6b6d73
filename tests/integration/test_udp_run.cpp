// End to end over loopback: `cms-ik run --drive sim --udp` fed by tools/send_reference.py;
// when the sender stops, the run comes to rest within the limits and exits with code 4.
#include "exit_codes.hpp"
#include "rt/udp_reference.hpp"

#include "json_check.hpp"
#include "log_table.hpp"
#include "temp_dir.hpp"

#include "cms/core/robot_model.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <string>
#include <thread>

#include <sys/wait.h>

#ifndef CMS_IK_EXE
#error "CMS_IK_EXE (path of the built cms-ik) must be defined by the build"
#endif

namespace {

int run_shell(const std::string& cmd) {
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

//! A loopback port nobody holds right now (bound and released; UDP has no TIME_WAIT).
std::uint16_t free_port() {
  cms::app::StreamSettings s;
  auto r = cms::app::UdpReference::open(s);
  REQUIRE(static_cast<bool>(r));
  return r.value()->port();
}

bool contains(const std::string& s, const std::string& piece) { return s.find(piece) != std::string::npos; }

}  // namespace

TEST_CASE("cms-ik run --udp follows send_reference.py paper-sec5, then stops at rest with exit code 4") {
  cms::test::TempDir dir("udp-run");
  const std::string port = std::to_string(free_port());
  const std::string run = "cd '" + dir.path().string() + "' && '" + CMS_IK_EXE +
                          "' run --drive sim --udp 127.0.0.1:" + port +
                          // Deadlines are not under test here: a loaded test machine must not end the run.
                          " --max-overruns 1000000 --log log.csv --summary summary.json --quiet > out.txt 2> err.txt";
  int code = -1;
  std::thread runner([&] { code = run_shell(run); });
  // The receiver binds before its loop starts; datagrams sent before that are only
  // lost (the run waits up to the 30 s start timeout), so a head start suffices.
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  const int sent = run_shell(std::string("python3 '") + CMS_SOURCE_DIR + "/tools/send_reference.py' --quiet --port " +
                             port + " --duration 2");
  runner.join();
  CHECK(sent == 0);
  CHECK(code == cms::app::kExitStreamTimeout);
  const std::string err = cms::test::read_file(dir.file("err.txt"));
  CHECK(contains(err, "stream_timeout"));

  const std::string summary = cms::test::read_file(dir.file("summary.json"));
  CHECK(cms::test::JsonCheck::validate(summary).empty());
  CHECK(contains(summary, "\"kind\": \"udp\""));
  CHECK(contains(summary, "\"final_state\": \"timed_out\""));
  CHECK(contains(summary, "\"bad_crc\": 0"));
  CHECK_FALSE(contains(summary, "\"accepted\": 0,"));

  const auto log = cms::test::LogTable::parse(cms::test::read_file(dir.file("log.csv")));
  REQUIRE(log.rows() > 200U);  // ~2 s streamed + 0.5 s timeout + the stop
  const auto& state = log.col("ref_state");
  std::size_t streaming = 0;
  std::size_t first_streaming = log.rows();
  for (std::size_t k = 0; k < log.rows(); ++k) {
    if (state[k] != 1.0) continue;
    ++streaming;
    first_streaming = std::min(first_streaming, k);
  }
  CHECK(streaming > 100U);
  CHECK(state.back() == 3.0);  // timed out
  // The ramp was followed: r_d's R grew by about 0.25 m/s over the ~2 s streamed.
  REQUIRE(first_streaming < log.rows());
  const auto& rd_R = log.col("rd_R_m");
  CHECK(rd_R.back() - rd_R[first_streaming] > 0.3);

  const cms::core::RobotModel m = cms::core::paper_default().robot;
  const std::size_t last = log.rows() - 1;
  for (int j = 0; j < 6; ++j) {
    const std::string n = std::to_string(j + 1);
    CAPTURE(n);
    CHECK(std::fabs(log.col("u" + n + "_rad_s")[last]) < 1.0e-3);  // at rest
    for (std::size_t k = 0; k < log.rows(); ++k) {
      const double q = log.col("q" + n + "_rad")[k];
      if (!(q >= m.q_min_rad(j) - 1e-9 && q <= m.q_max_rad(j) + 1e-9)) {
        FAIL_CHECK("joint ", n, " outside its limits at row ", k, ": ", q);
        break;
      }
    }
  }
}

TEST_CASE("cms-ik run --udp with a bad endpoint is a usage error naming it") {
  cms::test::TempDir dir("udp-run");
  const std::string base = "cd '" + dir.path().string() + "' && '" + CMS_IK_EXE + "' run --drive sim --udp ";
  CHECK(run_shell(base + "127.0.0.1:99999 2> err.txt") == cms::app::kExitUsage);
  CHECK(contains(cms::test::read_file(dir.file("err.txt")), "bad port"));
  CHECK(run_shell(base + "localhost:5005 2> err.txt") == cms::app::kExitUsage);
  CHECK(contains(cms::test::read_file(dir.file("err.txt")), "bad address"));
}
