// The cms-ik run executable from outside, in real time: SIGTERM/SIGINT during
// motion (rest, limits, complete log, exit 0), equivalence with cms-ik simulate,
// --realtime / --realtime-required on this machine, and bad command lines.
#include "json_check.hpp"
#include "log_table.hpp"
#include "temp_dir.hpp"

#include "app_config.hpp"

#include "cms/core/robot_model.hpp"

#include <doctest/doctest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <csignal>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include <fcntl.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#ifndef CMS_IK_EXE
#error "CMS_IK_EXE (path of the built cms-ik) must be defined by the build"
#endif

extern char** environ;

namespace {

// AddressSanitizer's runtime intercepts mlockall() and returns 0 without locking (locked shadow
// memory would be terabytes), so a sanitized cms-ik cannot fail that step; the other steps still can.
#if defined(__SANITIZE_ADDRESS__)
constexpr bool kMlockallIntercepted = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
constexpr bool kMlockallIntercepted = true;
#else
constexpr bool kMlockallIntercepted = false;
#endif
#else
constexpr bool kMlockallIntercepted = false;
#endif

using cms::test::LogTable;
using cms::test::TempDir;

struct Result {
  int code = -1;      //!< exit status, -1 if it did not exit normally
  int term_sig = 0;   //!< the signal that killed it, if any
  std::string out;
  std::string err;
};

//! Starts `argv` with stdout/stderr to files in `dir`; returns the pid.
pid_t spawn(const TempDir& dir, const std::vector<std::string>& argv) {
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, dir.file("stdout.txt").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&fa, 2, dir.file("stderr.txt").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = -1;
  const int rc = posix_spawnp(&pid, args[0], &fa, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  return rc == 0 ? pid : -1;
}

//! Waits up to `limit`; kills it (and fails) if it does not end by then.
Result wait_for(const TempDir& dir, pid_t pid, std::chrono::milliseconds limit) {
  Result r;
  const auto until = std::chrono::steady_clock::now() + limit;
  int status = 0;
  pid_t w = 0;
  while ((w = waitpid(pid, &status, WNOHANG)) == 0 && std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  if (w == 0) {
    kill(pid, SIGKILL);
    waitpid(pid, &status, 0);
  }
  if (WIFEXITED(status)) r.code = WEXITSTATUS(status);
  if (WIFSIGNALED(status)) r.term_sig = WTERMSIG(status);
  r.out = cms::test::read_file(dir.file("stdout.txt"));
  r.err = cms::test::read_file(dir.file("stderr.txt"));
  return r;
}

std::vector<std::string> cms_ik_args(const std::vector<std::string>& args) {
  std::vector<std::string> v{CMS_IK_EXE};
  v.insert(v.end(), args.begin(), args.end());
  return v;
}

Result run_to_end(const TempDir& dir, const std::vector<std::string>& argv) {
  return wait_for(dir, spawn(dir, argv), std::chrono::seconds(20));
}

bool contains(const std::string& s, const std::string& piece) { return s.find(piece) != std::string::npos; }
bool one_line(const std::string& s) { return !s.empty() && s.back() == '\n' && s.find('\n') == s.size() - 1; }

//! The number after "key": in the summary (first occurrence); NaN if absent.
double json_number(const std::string& json, const std::string& key) {
  const std::size_t at = json.find("\"" + key + "\": ");
  if (at == std::string::npos) return std::nan("");
  return std::strtod(json.c_str() + at + key.size() + 4, nullptr);
}

std::string jcol(const char* prefix, int j, const char* suffix) {
  return std::string(prefix) + std::to_string(j) + suffix;
}

//! Waits until the log at `path` holds a cycle record (header line + one more): the loop runs and
//! its signal handlers are in place. A fixed sleep from the spawn is not enough under a sanitizer
//! on a loaded machine (start-up alone took > 400 ms there). False after `limit`.
bool wait_for_first_record(const std::string& path, std::chrono::seconds limit) {
  const auto end = std::chrono::steady_clock::now() + limit;
  while (std::chrono::steady_clock::now() < end) {
    std::FILE* f = std::fopen(path.c_str(), "r");
    if (f != nullptr) {
      int lines = 0;
      for (int c = std::fgetc(f); c != EOF && lines < 2; c = std::fgetc(f)) lines += c == '\n' ? 1 : 0;
      std::fclose(f);
      if (lines >= 2) return true;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return false;
}

//! Rest, limits and completeness of a run stopped by `sig` `after` its first cycle was logged.
void check_signal_stop(int sig, const char* name, std::chrono::milliseconds after) {
  TempDir dir("rt-sig");
  const std::string log = dir.file("log.csv");
  const std::string sum = dir.file("sum.json");
  const pid_t pid = spawn(dir, cms_ik_args({"run", "--drive", "sim", "--scenario", "paper-sec5", "--log", log,
                                            "--summary", sum, "--quiet"}));
  REQUIRE(pid > 0);
  REQUIRE(wait_for_first_record(log, std::chrono::seconds(10)));
  std::this_thread::sleep_for(after);
  REQUIRE(kill(pid, sig) == 0);
  const Result r = wait_for(dir, pid, std::chrono::seconds(15));
  CAPTURE(r.err);
  CHECK(r.code == 0);
  CHECK(r.term_sig == 0);
  CHECK(r.err.empty());

  const std::string json = cms::test::read_file(sum);
  CHECK(cms::test::JsonCheck::validate(json).empty());
  CHECK(contains(json, std::string("\"exit_reason\": \"signal ") + name + "\""));
  CHECK(contains(json, "\"disabled\": true"));
  CHECK(contains(json, "\"at_rest\": true"));
  CHECK(json_number(json, "protection_faults") == 0.0);
  CHECK(json_number(json, "log_records_dropped") == 0.0);

  const LogTable t = LogTable::parse(cms::test::read_file(log));
  // Complete: one row per cycle executed, the stop included.
  REQUIRE(t.rows() > 10);
  CHECK(static_cast<double>(t.rows()) == json_number(json, "cycles_executed"));
  // Cut short, in motion: the scenario runs 20 s and moves from its start.
  const cms::core::RobotModel m = cms::core::paper_default().robot;
  const double stop_speed = cms::app::LoopSettings{}.stop_speed_rad_s;
  const std::vector<double>& stopping = t.col("stop_phase");
  std::size_t first_stop = t.rows();
  for (std::size_t k = 0; k < t.rows(); ++k) {
    if (stopping[k] != 0.0 && first_stop == t.rows()) first_stop = k;
  }
  REQUIRE(first_stop < t.rows());
  for (std::size_t k = first_stop; k < t.rows(); ++k) CHECK(stopping[k] != 0.0);
  double speed_at_signal = 0.0;
  for (int j = 1; j <= cms::core::kJoints; ++j) {
    speed_at_signal = std::fmax(speed_at_signal, std::fabs(t.col(jcol("u", j, "_rad_s"))[first_stop]));
    // At rest in the last row.
    CHECK(std::fabs(t.col(jcol("u", j, "_rad_s")).back()) < stop_speed);
  }
  CHECK(speed_at_signal > 10 * stop_speed);
  // Every measured position and every target inside the joint range.
  std::size_t outside = 0;
  for (int j = 1; j <= cms::core::kJoints; ++j) {
    const double lo = m.q_min_rad(j - 1) - 1e-12;
    const double hi = m.q_max_rad(j - 1) + 1e-12;
    for (const char* c : {"q", "target"}) {
      for (const double q : t.col(jcol(c, j, "_rad"))) outside += (q < lo || q > hi) ? 1U : 0U;
    }
  }
  CHECK(outside == 0);
}

std::string read_text(const TempDir& dir, const char* name) { return cms::test::read_file(dir.file(name)); }

}  // namespace

TEST_CASE("SIGTERM during motion: at rest within limits, drive disabled, log complete, exit 0") {
  check_signal_stop(SIGTERM, "SIGTERM", std::chrono::milliseconds(1500));
}

TEST_CASE("SIGINT (Ctrl-C) does the same") { check_signal_stop(SIGINT, "SIGINT", std::chrono::milliseconds(400)); }

TEST_CASE("in real time with no delay, the trajectory is cms-ik simulate's") {
  TempDir dir("rt-eq-exe");
  const Result sim = run_to_end(dir, cms_ik_args({"simulate", "--scenario", "paper-sec5", "--duration", "2", "--log",
                                                  dir.file("sim.csv"), "--summary", dir.file("sim.json"), "--quiet"}));
  REQUIRE(sim.code == 0);
  const Result rt = run_to_end(dir, cms_ik_args({"run", "--drive", "sim", "--scenario", "paper-sec5", "--duration", "2",
                                                 "--delay", "0", "--log", dir.file("rt.csv"), "--summary",
                                                 dir.file("rt.json"), "--quiet"}));
  CAPTURE(rt.err);
  REQUIRE(rt.code == 0);
  const LogTable a = LogTable::parse(read_text(dir, "sim.csv"));
  const LogTable b = LogTable::parse(read_text(dir, "rt.csv"));
  REQUIRE(b.rows() >= a.rows());
  // An overrun skips periods (a different, still valid, trajectory): compare up to it.
  std::size_t n = a.rows();
  for (std::size_t k = 0; k < a.rows(); ++k) {
    if (b.col("overrun")[k] != 0.0) {
      n = k + 1;
      MESSAGE("the real-time run overran at row " << k << " (machine busy): compared up to there");
      break;
    }
  }
  double max_dq = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    for (int j = 1; j <= cms::core::kJoints; ++j) {
      max_dq = std::fmax(max_dq, std::fabs(a.col(jcol("q", j, "_rad"))[k] - b.col(jcol("q", j, "_rad"))[k]));
    }
  }
  MESSAGE("max |dq| over " << n << " rows: " << max_dq << " rad");
  CHECK(max_dq <= 1e-9);
}

TEST_CASE("--realtime-required: either every step is applied, or exit 7 naming the failed step") {
  TempDir dir("rt-req");
  const Result r = run_to_end(dir, cms_ik_args({"run", "--drive", "sim", "--scenario", "paper-sec5", "--duration",
                                                "0.3", "--realtime-required", "--priority", "10", "--cpu", "0", "--log",
                                                dir.file("log.csv"), "--summary", dir.file("sum.json"), "--quiet"}));
  CAPTURE(r.err);
  if (r.code == 0) {
    const std::string json = read_text(dir, "sum.json");
    CHECK(contains(json, "\"requested\": true"));
    CHECK(contains(json, "\"required\": true"));
    CHECK(contains(json, "SCHED_FIFO priority 10"));
    CHECK_FALSE(contains(json, "\"ok\": false"));
    MESSAGE("this machine grants mlockall, SCHED_FIFO and pinning");
  } else {
    CHECK(r.code == 7);
    CHECK(one_line(r.err));
    CHECK(contains(r.err, "--realtime-required: step "));
    CHECK((contains(r.err, "mlockall") || contains(r.err, "SCHED_FIFO") || contains(r.err, "CPU pinning")));
    CHECK_FALSE(std::filesystem::exists(dir.file("log.csv")));
  }
}

TEST_CASE("without the privileges: --realtime-required exits 7 naming the step, --realtime warns and runs") {
  // An unprivileged user with no locked-memory and no real-time allowance.
  if (std::system("command -v setpriv > /dev/null && command -v prlimit > /dev/null") != 0 || geteuid() != 0) {
    MESSAGE("skipped: needs root, setpriv and prlimit to drop the privileges");
    return;
  }
  TempDir dir("rt-noperm");
  chmod(dir.path().c_str(), 0777);
  const std::vector<std::string> drop = {"prlimit", "--memlock=0:0", "--rtprio=0:0", "setpriv", "--reuid=65534",
                                         "--regid=65534", "--clear-groups", "--inh-caps=-all", "--bounding-set=-all",
                                         CMS_IK_EXE};
  auto with = [&](const std::vector<std::string>& extra) {
    std::vector<std::string> v = drop;
    for (const char* a : {"run", "--drive", "sim", "--scenario", "paper-sec5", "--duration", "0.3", "--quiet"}) {
      v.emplace_back(a);
    }
    v.insert(v.end(), extra.begin(), extra.end());
    v.insert(v.end(), {"--log", dir.file("log.csv"), "--summary", dir.file("sum.json")});
    return v;
  };
  const Result req = run_to_end(dir, with({"--realtime-required"}));
  CAPTURE(req.err);
  CHECK(req.code == 7);
  CHECK(one_line(req.err));
  if (kMlockallIntercepted) {
    CHECK(contains(req.err, "cms-ik run: --realtime-required: step SCHED_FIFO priority "));
  } else {
    CHECK(contains(req.err, "cms-ik run: --realtime-required: step mlockall(MCL_CURRENT|MCL_FUTURE): "));
  }
  CHECK(contains(req.err, "nothing was moved"));
  CHECK_FALSE(std::filesystem::exists(dir.file("log.csv")));

  const Result opt = run_to_end(dir, with({"--realtime"}));
  CAPTURE(opt.err);
  CHECK(opt.code == 0);
  if (!kMlockallIntercepted) CHECK(contains(opt.err, "warning: --realtime: step mlockall(MCL_CURRENT|MCL_FUTURE) failed"));
  CHECK(contains(opt.err, "warning: --realtime: step SCHED_FIFO priority " +
                              std::to_string(cms::app::LoopSettings{}.rt_priority) + " failed"));
  CHECK(contains(read_text(dir, "sum.json"), "\"ok\": false"));
}

TEST_CASE("bad command lines: exit 2, one line on stderr, nothing moves, nothing written") {
  TempDir dir("rt-usage");
  struct Case {
    std::vector<std::string> args;
    std::string expected;
  };
  const std::string missing = dir.file("missing.csv");
  const std::vector<Case> cases = {
      {{"run"}, "--drive is required, expected --drive sim"},
      {{"run", "--drive", "can"}, "--drive can needs --iface IFACE"},
      {{"run", "--drive", "sim", "--iface", "can0"}, "--iface applies only with --drive can"},
      {{"run", "--drive", "can", "--iface", "vcan0", "--delay", "0"}, "--delay sets the simulated drive's plant delay"},
      {{"run", "--drive", "ethercat"}, "--drive 'ethercat' is not a drive, expected sim or can"},
      {{"run", "--drive", "sim", "--priority", "10"}, "--priority applies only with --realtime"},
      {{"run", "--drive", "sim", "--cpu", "0"}, "--cpu applies only with --realtime"},
      {{"run", "--drive", "sim", "--realtime", "--priority", "99"}, "--priority '99' is not valid"},
      {{"run", "--drive", "sim", "--realtime", "--cpu", "100000"}, "--cpu '100000' is not valid"},
      {{"run", "--drive", "sim", "--delay", "-1"}, "--delay '-1' is not valid, expected seconds >= 0"},
      {{"run", "--drive", "sim", "--delay", "5"}, "--delay '5' is not valid"},
      {{"run", "--drive", "sim", "--max-overruns", "0"}, "--max-overruns '0' is not valid"},
      {{"run", "--drive", "sim", "--duration", "0"}, "--duration '0' is not valid"},
      {{"run", "--drive", "sim", "--scenario", "nope"}, "unknown scenario 'nope'"},
      {{"run", "--drive", "sim", "--scenario", "paper-sec5", "--reference", missing}, "mutually exclusive"},
      {{"run", "--drive", "sim", "--reference", missing}, "missing.csv"},
      {{"run", "--drive", "sim", "--log", "/nonexistent-dir/x.csv"}, "cannot create the log file"},
      {{"run", "--drive", "sim", "--frobnicate"}, "unknown option '--frobnicate'"},
      {{"run", "--drive", "sim", "--quiet=1"}, "--quiet takes no value"},
  };
  for (const Case& c : cases) {
    std::string joined;
    for (const std::string& a : c.args) joined += a + " ";
    CAPTURE(joined);
    const Result r = run_to_end(dir, cms_ik_args(c.args));
    CHECK(r.code == 2);
    CHECK(one_line(r.err));
    CHECK(contains(r.err, "cms-ik run: "));
    CHECK(contains(r.err, c.expected));
    CHECK(r.out.empty());
    CHECK_FALSE(std::filesystem::exists(dir.file("cms-ik-run-log.csv")));
    CHECK_FALSE(std::filesystem::exists("cms-ik-run-log.csv"));
  }
}

TEST_CASE("run --help names every option, and cms-ik --help names run") {
  TempDir dir("rt-help");
  const Result r = run_to_end(dir, cms_ik_args({"run", "--help"}));
  CHECK(r.code == 0);
  for (const char* opt : {"--drive KIND", "--scenario NAME", "--reference FILE.csv", "--duration S", "--delay S",
                          "--log FILE.csv", "--summary FILE.json", "--realtime", "--realtime-required", "--priority N",
                          "--cpu N", "--max-overruns N", "--no-compensation", "--quiet", "--help", "wake_latency_us", "stop_phase",
                          "Exit codes"}) {
    CAPTURE(opt);
    CHECK(contains(r.out, opt));
  }
  const Result m = run_to_end(dir, cms_ik_args({"--help"}));
  CHECK(contains(m.out, "cms-ik run --drive sim"));
}
