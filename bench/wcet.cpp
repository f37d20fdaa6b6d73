// cms_wcet: worst-case execution time of ik_step over >= 1e6 adversarial cycles, hot and cold cache,
// with compute time (thread CPU time, re-measured minima) separated from OS noise (wall - CPU).
//
// Usage: cms_wcet [--cycles N] [--cold-seconds S] [--evict-mb MB] [--seed S] [--json FILE]
// The inputs are tests/support/adversarial_cycles.hpp (the timing test's): random configurations
// over the full joint range, exact and near singularities, R -> 0, pitch -> 90 deg, all or some
// joints locked, non-finite inputs, maximum scaling. Phases:
//   hot   every input is run once untimed, then timed twice (code and data in cache);
//   cold  before each of the two timed runs a buffer larger than the last-level cache is read
//         and written (evicted);
//   worst the slowest inputs of each phase (by the smaller of their two wall times) are re-run many
//         times: the minimum over
//         the re-runs is their compute time without OS noise (a preemption, an interrupt or the
//         hypervisor cannot make a run faster), the maximum of those minima the compute WCET,
//         and its input is printed.
// Single runs are timed with CLOCK_MONOTONIC (the compute time, ~20 ns to read) and
// CLOCK_THREAD_CPUTIME_ID (a system call, ~1 us): wall - CPU is the time the thread did not run
// (preemption in this OS). Time the hypervisor takes from a VM's vCPU shows in neither clock's
// difference, which is why the compute WCET comes from the re-runs.
#include "adversarial_cycles.hpp"

#include "cms/core/ik_step.hpp"

#include <sched.h>
#include <sys/mman.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cinttypes>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

namespace {

using cms::core::ControllerConfig;
using cms::core::IkOutput;
using cms::core::IkState;
using cms::test::AdversarialCycle;
using cms::test::AdversarialGenerator;

std::int64_t now_ns(clockid_t id) noexcept {
  timespec ts{};
  clock_gettime(id, &ts);
  // int64 arithmetic: on 32-bit targets tv_sec * 1e9 overflows a 32-bit long.
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000LL + static_cast<std::int64_t>(ts.tv_nsec);
}

struct Timing {
  std::int64_t cpu_ns;
  std::int64_t wall_ns;
};

volatile double g_sink = 0.0;  // keeps the optimiser from dropping results

ControllerConfig config_for(const ControllerConfig& base, const AdversarialCycle& c) {
  ControllerConfig cfg = base;
  cfg.ik.scaling = c.policy;
  cfg.ik.compensate_locked = c.compensate;
  return cfg;
}

// The thread CPU clock is read outside the monotonic one, so the wall time holds only the
// monotonic clock's own (vDSO) cost; both overheads are measured and subtracted.
Timing timed_step(const ControllerConfig& cfg, const AdversarialCycle& c, IkOutput& out) noexcept {
  IkState st = c.state;
  const std::int64_t c0 = now_ns(CLOCK_THREAD_CPUTIME_ID);
  const std::int64_t w0 = now_ns(CLOCK_MONOTONIC);
  out = cms::core::ik_step(cfg, c.in, st);
  const std::int64_t w1 = now_ns(CLOCK_MONOTONIC);
  const std::int64_t c1 = now_ns(CLOCK_THREAD_CPUTIME_ID);
  return {c1 - c0, w1 - w0};
}

Timing clock_overhead() noexcept {
  std::vector<std::int64_t> cpu;
  std::vector<std::int64_t> wall;
  for (int i = 0; i < 20000; ++i) {
    const std::int64_t c0 = now_ns(CLOCK_THREAD_CPUTIME_ID);
    const std::int64_t w0 = now_ns(CLOCK_MONOTONIC);
    const std::int64_t w1 = now_ns(CLOCK_MONOTONIC);
    const std::int64_t c1 = now_ns(CLOCK_THREAD_CPUTIME_ID);
    cpu.push_back(c1 - c0);
    wall.push_back(w1 - w0);
  }
  std::sort(cpu.begin(), cpu.end());
  std::sort(wall.begin(), wall.end());
  return {cpu.front(), wall.front()};  // the minimum: what a run costs at best
}

class Evictor {
 public:
  explicit Evictor(std::size_t bytes) : buf_(bytes / sizeof(std::uint64_t), 1) {}
  void evict() noexcept {
    std::uint64_t acc = 0;
    for (std::size_t i = 0; i < buf_.size(); i += 8) {  // one read per 64-byte line
      acc += buf_[i];
      buf_[i] = acc;  // a write too, so the lines are owned (and the old owners' copies gone)
    }
    g_sink = g_sink + static_cast<double>(acc & 1U);
  }
  std::size_t bytes() const noexcept { return buf_.size() * sizeof(std::uint64_t); }

 private:
  std::vector<std::uint64_t> buf_;
};

struct Stats {
  std::int64_t median = 0;
  std::int64_t p999 = 0;
  std::int64_t max = 0;
};

Stats stats_of(std::vector<std::int64_t> v) {
  Stats s;
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  const auto at = [&](double q) { return v[std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())))]; };
  s.median = at(0.5);
  s.p999 = at(0.999);
  s.max = v.back();
  return s;
}

struct Worst {
  std::int64_t ns = 0;
  AdversarialCycle cycle;
};

// Keeps the K slowest inputs (by the smaller of their two timed runs) of a phase.
class WorstSet {
 public:
  explicit WorstSet(std::size_t k) : k_(k) {}
  void offer(std::int64_t ns, const AdversarialCycle& c) {
    if (items_.size() < k_) {
      items_.push_back({ns, c});
    } else {
      auto it = std::min_element(items_.begin(), items_.end(), [](const Worst& a, const Worst& b) { return a.ns < b.ns; });
      if (ns <= it->ns) return;
      *it = {ns, c};
    }
  }
  const std::vector<Worst>& items() const { return items_; }

 private:
  std::size_t k_;
  std::vector<Worst> items_;
};

struct PhaseResult {
  std::string name;
  std::size_t cycles = 0;
  Stats cpu;
  Stats wall;
  Stats noise;             // wall - cpu per cycle
  Stats best;              // per input, the smaller wall time of its two timed runs
  std::size_t preempted = 0;  // cycles with wall - cpu > 1 us
  std::int64_t compute_wcet_ns = 0;  // max over the re-run worst inputs of their min wall time
  AdversarialCycle worst;
  IkOutput worst_out;
  int reruns = 0;
  std::size_t rerun_inputs = 0;
  double seconds = 0.0;
};

// The re-measurement: each of the slowest inputs again `reruns` times (evicting first when
// cold); its minimum is its compute time.
void rerun_worst(const ControllerConfig& base, const WorstSet& ws, int reruns, Evictor* ev, const Timing& ovh,
                 PhaseResult& r) {
  r.reruns = reruns;
  r.rerun_inputs = ws.items().size();
  for (const Worst& w : ws.items()) {
    const ControllerConfig cfg = config_for(base, w.cycle);
    std::int64_t best = INT64_MAX;
    IkOutput out;
    for (int k = 0; k < reruns; ++k) {
      if ((k & 63) == 63) {
        const timespec nap{0, 2'000'000};  // RT throttling, as in the phases
        nanosleep(&nap, nullptr);
      }
      if (ev != nullptr) {
        ev->evict();
      } else {
        IkState st = w.cycle.state;
        out = cms::core::ik_step(cfg, w.cycle.in, st);  // hot: warm up
      }
      const Timing t = timed_step(cfg, w.cycle, out);
      best = std::min(best, t.wall_ns - ovh.wall_ns);
    }
    if (best > r.compute_wcet_ns) {
      r.compute_wcet_ns = best;
      r.worst = w.cycle;
      r.worst_out = out;
    }
  }
}

void print_vec(std::FILE* f, const char* name, const cms::core::Vec6& v, const char* sep) {
  std::fprintf(f, "\"%s\": [", name);
  // JSON has no NaN or infinity, and the worst input may well be a non-finite one: those go
  // out as the strings "nan", "inf", "-inf".
  for (int i = 0; i < 6; ++i) {
    const double x = v(i);
    if (std::isfinite(x)) {
      std::fprintf(f, "%.17g", x);
    } else {
      std::fprintf(f, "\"%s\"", std::isnan(x) ? "nan" : (x > 0 ? "inf" : "-inf"));
    }
    std::fprintf(f, "%s", i < 5 ? ", " : "");
  }
  std::fprintf(f, "]%s", sep);
}

void print_phase(const PhaseResult& r) {
  const auto us = [](std::int64_t ns) { return static_cast<double>(ns) / 1000.0; };
  std::printf("%-5s %9zu cycles in %6.1f s | wall: median %6.2f  p99.9 %6.2f  max %8.2f us | thread CPU: median "
              "%6.2f  p99.9 %6.2f  max %7.2f us\n",
              r.name.c_str(), r.cycles, r.seconds, us(r.wall.median), us(r.wall.p999), us(r.wall.max), us(r.cpu.median),
              us(r.cpu.p999), us(r.cpu.max));
  std::printf("      per input, min of its 2 runs: median %.2f  p99.9 %.2f  max %.2f us\n", us(r.best.median),
              us(r.best.p999), us(r.best.max));
  std::printf("      OS noise (wall - CPU): median %.2f  p99.9 %.2f  max %.2f us, %zu cycles preempted (> 1 us)\n",
              us(r.noise.median), us(r.noise.p999), us(r.noise.max), r.preempted);
  std::printf("      compute WCET (the %zu slowest inputs re-run %d times, minimum): %.2f us = %.3f %% of Ts = 12 ms; worst "
              "input: %s, status %u, locked 0x%02x, %d eq. (10) passes, scale case %d, policy %s, compensation %s\n",
              r.rerun_inputs, r.reruns, us(r.compute_wcet_ns), us(r.compute_wcet_ns) / 12000.0 * 100.0,
              cms::test::cycle_kind_name(r.worst.kind), r.worst_out.diag.status,
              static_cast<unsigned>(r.worst_out.diag.locked), r.worst_out.diag.lock_passes,
              static_cast<int>(r.worst_out.diag.scale_case),
              r.worst.policy == cms::core::ScalingPolicy::ClosestPoint ? "closest" : "increment",
              r.worst.compensate ? "on" : "off");
}

void json_phase(std::FILE* f, const PhaseResult& r, const char* sep) {
  const auto us = [](std::int64_t ns) { return static_cast<double>(ns) / 1000.0; };
  std::fprintf(f,
               "  \"%s\": {\"cycles\": %zu, \"seconds\": %.2f, \"cpu_us\": {\"median\": %.3f, \"p99_9\": %.3f, "
               "\"max\": %.3f}, \"wall_us\": {\"median\": %.3f, \"p99_9\": %.3f, \"max\": %.3f}, \"min_of_2_us\": "
               "{\"median\": %.3f, \"p99_9\": %.3f, \"max\": %.3f}, \"noise_us\": {\"median\": %.3f, \"p99_9\": %.3f, \"max\": %.3f}, \"preempted_cycles\": %zu, \"reruns\": %d, "
               "\"rerun_inputs\": %zu, \"compute_wcet_us\": %.3f,\n    \"worst_input\": {\"kind\": \"%s\", \"policy\": \"%s\", "
               "\"compensation\": %s, \"has_reference\": %s, \"status\": %u, \"locked\": %u, \"lock_passes\": %d, ",
               r.name.c_str(), r.cycles, r.seconds, us(r.cpu.median), us(r.cpu.p999), us(r.cpu.max), us(r.wall.median),
               us(r.wall.p999), us(r.wall.max), us(r.best.median), us(r.best.p999), us(r.best.max), us(r.noise.median),
               us(r.noise.p999), us(r.noise.max), r.preempted,
               r.reruns, r.rerun_inputs, us(r.compute_wcet_ns), cms::test::cycle_kind_name(r.worst.kind),
               r.worst.policy == cms::core::ScalingPolicy::ClosestPoint ? "closest" : "increment",
               r.worst.compensate ? "true" : "false", r.worst.in.has_reference ? "true" : "false",
               r.worst_out.diag.status, static_cast<unsigned>(r.worst_out.diag.locked), r.worst_out.diag.lock_passes);
  print_vec(f, "q_rad", r.worst.in.q_meas_rad, ", ");
  print_vec(f, "u_prev_rad_s", r.worst.in.u_prev_rad_s, ", ");
  print_vec(f, "r_d", r.worst.in.r_d, ", ");
  print_vec(f, "rd_dot", r.worst.in.rd_dot, "");
  std::fprintf(f, "}}%s\n", sep);
}

std::size_t llc_bytes() {
  const long l3 = sysconf(_SC_LEVEL3_CACHE_SIZE);
  return l3 > 0 ? static_cast<std::size_t>(l3) : 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::size_t cycles = 1'000'000;
  double cold_seconds = 60.0;
  std::size_t evict_mb = 0;  // 0: 2 x LLC, at most 64 MB (see below)
  std::uint64_t seed = 0x3cce'7001ULL;
  const char* json = nullptr;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has = i + 1 < argc;
    if (a == "--cycles" && has) {
      cycles = std::strtoull(argv[++i], nullptr, 10);
    } else if (a == "--cold-seconds" && has) {
      cold_seconds = std::strtod(argv[++i], nullptr);
    } else if (a == "--evict-mb" && has) {
      evict_mb = std::strtoull(argv[++i], nullptr, 10);
    } else if (a == "--seed" && has) {
      seed = std::strtoull(argv[++i], nullptr, 0);
    } else if (a == "--json" && has) {
      json = argv[++i];
    } else {
      std::fprintf(stderr, "usage: cms_wcet [--cycles N] [--cold-seconds S] [--evict-mb MB] [--seed S] [--json FILE]\n");
      return 2;
    }
  }

  // The conditions of a real-time run, as far as the machine allows; each is reported.
  cpu_set_t set;
  CPU_ZERO(&set);
  const long ncpu = sysconf(_SC_NPROCESSORS_ONLN);
  const int cpu = static_cast<int>(ncpu > 1 ? ncpu - 1 : 0);
  CPU_SET(static_cast<std::size_t>(cpu), &set);
  const bool pinned = sched_setaffinity(0, sizeof(set), &set) == 0;
  sched_param sp{};
  sp.sched_priority = 80;
  const bool fifo = sched_setscheduler(0, SCHED_FIFO, &sp) == 0;
  const bool locked = mlockall(MCL_CURRENT | MCL_FUTURE) == 0;

  // The L3 of this EPYC is per CCD (32 MB) while sysconf reports the whole package; 2 x LLC
  // capped at 64 MB evicts the CCD's cache (a cap keeps the cold phase within its time budget).
  const std::size_t llc = llc_bytes();
  const std::size_t evict_bytes = evict_mb > 0 ? evict_mb << 20U
                                               : std::min<std::size_t>(llc > 0 ? 2 * llc : (64U << 20U), 64U << 20U);
  Evictor evictor(evict_bytes);
  const Timing ovh = clock_overhead();
  std::printf("cms_wcet: CPU %d (pinned: %s), SCHED_FIFO 80: %s, mlockall: %s, LLC (sysconf) %zu KiB, eviction buffer "
              "%zu MiB, clock overhead subtracted: CPU %" PRId64 " ns, wall %" PRId64 " ns\n",
              cpu, pinned ? "yes" : "no", fifo ? "yes" : "no (not permitted)", locked ? "yes" : "no", llc >> 10U,
              evictor.bytes() >> 20U, ovh.cpu_ns, ovh.wall_ns);
  std::fflush(stdout);

  const ControllerConfig base = cms::core::paper_default();
  std::vector<PhaseResult> results;

  for (int phase = 0; phase < 2; ++phase) {
    const bool cold = phase == 1;
    PhaseResult r;
    r.name = cold ? "cold" : "hot";
    AdversarialGenerator gen(seed + static_cast<std::uint64_t>(phase));
    WorstSet worst(cold ? 16 : 64);
    std::vector<std::int64_t> cpu_ns;
    std::vector<std::int64_t> wall_ns;
    std::vector<std::int64_t> noise_ns;
    std::vector<std::int64_t> best_ns;
    const std::size_t n = cycles;
    cpu_ns.reserve(n);
    best_ns.reserve(n);
    wall_ns.reserve(n);
    noise_ns.reserve(n);
    const auto t0 = std::chrono::steady_clock::now();
    IkOutput out;
    for (std::size_t i = 0; i < n; ++i) {
      // A SCHED_FIFO thread that never sleeps is stopped for 50 ms every second by the kernel's
      // RT throttling (sched_rt_runtime_us = 950000); the 12 ms loop sleeps > 99 % of the time
      // and never meets it. A 2 ms sleep every ~50 ms of work keeps the benchmark like the loop.
      if ((i & 4095U) == 0 && i > 0) {
        const timespec nap{0, 2'000'000};
        nanosleep(&nap, nullptr);
      }
      const AdversarialCycle c = gen.next(base);
      const ControllerConfig cfg = config_for(base, c);
      if (cold) {
        evictor.evict();
        if ((i & 63U) == 0 &&
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() > cold_seconds) {
          break;
        }
      } else {
        IkState st = c.state;
        out = cms::core::ik_step(cfg, c.in, st);
        g_sink = g_sink + out.u_rad_s(0);
      }
      const Timing t = timed_step(cfg, c, out);
      g_sink = g_sink + out.u_rad_s(0);
      // A second timed run of the same input (after another eviction when cold): the smaller of
      // the two is the input's compute time unless noise hit both runs, which is what selects
      // the candidates for the re-runs and gives the noise-free distribution.
      if (cold) evictor.evict();
      const Timing t2 = timed_step(cfg, c, out);
      const std::int64_t cpu_t = t.cpu_ns - ovh.cpu_ns;
      const std::int64_t wall_t = t.wall_ns - ovh.wall_ns;
      const std::int64_t best_t = std::min(wall_t, t2.wall_ns - ovh.wall_ns);
      cpu_ns.push_back(cpu_t);
      wall_ns.push_back(wall_t);
      best_ns.push_back(best_t);
      noise_ns.push_back(std::max<std::int64_t>(0, wall_t - cpu_t));
      if (wall_t - cpu_t > 1000) ++r.preempted;
      worst.offer(best_t, c);
    }
    r.cycles = cpu_ns.size();
    r.cpu = stats_of(cpu_ns);
    r.wall = stats_of(wall_ns);
    r.noise = stats_of(noise_ns);
    r.best = stats_of(best_ns);
    rerun_worst(base, worst, cold ? 10 : 200, cold ? &evictor : nullptr, ovh, r);
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    print_phase(r);
    std::fflush(stdout);
    results.push_back(r);
  }

  if (json != nullptr) {
    std::FILE* f = std::fopen(json, "w");
    if (f == nullptr) {
      std::fprintf(stderr, "cms_wcet: cannot write %s\n", json);
      return 1;
    }
    std::fprintf(f,
                 "{\n  \"pinned_cpu\": %s, \"sched_fifo\": %s, \"mlockall\": %s, \"evict_mib\": %zu, "
                 "\"clock_overhead_ns\": {\"cpu\": %" PRId64 ", \"wall\": %" PRId64 "},\n",
                 pinned ? "true" : "false", fifo ? "true" : "false", locked ? "true" : "false", evictor.bytes() >> 20U,
                 ovh.cpu_ns, ovh.wall_ns);
    for (std::size_t i = 0; i < results.size(); ++i) json_phase(f, results[i], i + 1 < results.size() ? "," : "");
    std::fprintf(f, "}\n");
    std::fclose(f);
  }
  return g_sink == 12345.678 ? 3 : 0;  // never: only keeps g_sink observable
}
