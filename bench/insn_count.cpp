// cms_insn_count: runs N IK cycles of one input family, each ik_step call inside a marked region,
// so that tools/instruction_counts.py can count the instructions of every single cycle.
//
// Usage: cms_insn_count --case NAME [--cycles N] | --list
// Region of cycle k: cms_insn_mark(); [callgrind: collect on] ik_step [collect off];
// cms_insn_mark(); [callgrind: dump]. Under callgrind (--collect-atstart=no) each dump holds one
// cycle; under qemu the plugin bench/qemu_insn_plugin.c reads its instruction counter at every
// entry of cms_insn_mark. Case `empty` runs the same regions without the call: the harness's own
// instructions, subtracted by the script. One line per cycle on stdout:
//   cycle <k> passes <eq. 10 passes> locked 0x<mask> status <bits> policy <p> compensate <0|1> scale <case>
// Inputs are computed before the first region; one untimed call warms up first (and the
// binary is linked -z now, so no lazy PLT binding lands inside a region).
#include "adversarial_cycles.hpp"
#include "bench_data.hpp"

#include "cms/core/ik_step.hpp"

#if __has_include(<valgrind/callgrind.h>)
#include <valgrind/callgrind.h>
#define CMS_COLLECT_TOGGLE() CALLGRIND_TOGGLE_COLLECT
#define CMS_COLLECT_DUMP() CALLGRIND_DUMP_STATS
#else  // e.g. cross builds: the qemu plugin needs only the marker
#define CMS_COLLECT_TOGGLE() static_cast<void>(0)
#define CMS_COLLECT_DUMP() static_cast<void>(0)
#endif

#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

// The region boundary the qemu plugin looks for (by symbol name): not inlined, not elided.
extern "C" __attribute__((noipa)) void cms_insn_mark() noexcept { asm volatile("" ::: "memory"); }

namespace {

namespace core = cms::core;
using cms::bench::IkCase;
using cms::bench::Rng;
using cms::bench::Set;
using cms::test::CycleKind;

struct Cycle {
  core::IkInput in;
  core::IkState state;
  core::ScalingPolicy policy;
  bool compensate;
};

Cycle from_case(const core::ControllerConfig& cfg, const IkCase& c) {
  return {c.in, c.state, cfg.ik.scaling, cfg.ik.compensate_locked};
}

std::vector<Cycle> from_cases(const core::ControllerConfig& cfg, const std::vector<IkCase>& cases) {
  std::vector<Cycle> out;
  for (const IkCase& c : cases) out.push_back(from_case(cfg, c));
  return out;
}

std::vector<Cycle> generated(const core::ControllerConfig& cfg, CycleKind kind, int n, std::uint64_t seed) {
  cms::test::AdversarialGenerator gen(seed);
  std::vector<Cycle> out;
  for (int k = 0; k < n; ++k) {
    const cms::test::AdversarialCycle c = kind == CycleKind::kCount ? gen.next(cfg) : gen.make(cfg, kind);
    out.push_back({c.in, c.state, c.policy, c.compensate});
  }
  return out;
}

double bad_value(Rng& rng) {
  constexpr std::array<double, 3> kBad = {std::numeric_limits<double>::quiet_NaN(),
                                          std::numeric_limits<double>::infinity(),
                                          -std::numeric_limits<double>::infinity()};
  return kBad[static_cast<std::size_t>(rng.integer(0, 2))];
}

// Singular configurations of the nominal set: exact (elbow stretched, wrist straight, both) or
// within 1e-12 .. 1e-3 rad of it.
std::vector<Cycle> singular(const core::ControllerConfig& cfg, int n, bool exact) {
  std::vector<core::Vec6> qs = cms::bench::configurations(cfg, Set::Nominal, n, exact ? 21 : 22);
  Rng rng(exact ? 210 : 220);
  for (std::size_t k = 0; k < qs.size(); ++k) {
    const double d = exact ? 0.0 : (rng.integer(0, 1) == 0 ? 1.0 : -1.0) * std::pow(10.0, rng.uniform(-12.0, -3.0));
    const std::size_t which = k % 3;  // elbow, wrist, both
    if (which != 1) qs[k](2) = cms::bench::q3_stretched(cfg.robot) + d;
    if (which != 0) qs[k](4) = d;
  }
  return from_cases(cfg, cms::bench::ik_cases_at(cfg, qs, exact ? 23 : 24));
}

// Measured q outside [q_min, q_max] (a random non-empty subset, 1e-4 .. 0.1 rad beyond).
std::vector<Cycle> out_of_range(const core::ControllerConfig& cfg, int n) {
  const core::RobotModel& m = cfg.robot;
  std::vector<core::Vec6> qs = cms::bench::configurations(cfg, Set::Nominal, n, 31);
  Rng rng(310);
  for (core::Vec6& q : qs) {
    const int subset = rng.integer(1, 63);
    for (int i = 0; i < core::kJoints; ++i) {
      if (((subset >> i) & 1) == 0) continue;
      const double e = std::pow(10.0, rng.uniform(-4.0, -1.0));
      q(i) = rng.integer(0, 1) == 0 ? m.q_max_rad(i) + e : m.q_min_rad(i) - e;
    }
  }
  return from_cases(cfg, cms::bench::ik_cases_at(cfg, qs, 32));
}

enum class Bad : std::uint8_t { Measurement, Reference, PrevCommand };

// Nominal cycles with one input rejected: a non-finite measured q (the early braking path), a
// non-finite reference or rate (held), a previous command non-finite or beyond qd_max (clamped).
std::vector<Cycle> rejected(const core::ControllerConfig& cfg, int n, Bad what) {
  const auto seed = static_cast<std::uint64_t>(40 + static_cast<int>(what));
  std::vector<Cycle> out = from_cases(cfg, cms::bench::ik_cases(cfg, Set::Nominal, n, seed));
  Rng rng(seed * 10);
  for (Cycle& c : out) {
    const int i = rng.integer(0, core::kJoints - 1);
    switch (what) {
      case Bad::Measurement:
        c.in.q_meas_rad(i) = bad_value(rng);
        break;
      case Bad::Reference:
        if (rng.integer(0, 1) == 0) {
          c.in.r_d(i) = bad_value(rng);
        } else {
          c.in.rd_dot(i) = bad_value(rng);
        }
        break;
      case Bad::PrevCommand:
        c.in.u_prev_rad_s(i) = rng.integer(0, 1) == 0 ? bad_value(rng) : 3.0 * cfg.robot.qd_max_rad_s(i);
        break;
    }
  }
  return out;
}

// Every locked input twice in a row, eq. (10) compensation on, then off: the difference of the
// pair's counts is the cost of that cycle's eq. (10) re-solutions (the script divides by passes).
std::vector<Cycle> pass_cost_pairs(const core::ControllerConfig& cfg, int n) {
  const int inputs = (n + 1) / 2;
  std::vector<Cycle> src = from_cases(cfg, cms::bench::ik_cases(cfg, Set::Locked, inputs / 3 + 1, 51));
  for (const Cycle& c : generated(cfg, CycleKind::SomeLocked, inputs / 3 + 1, 0x1c07)) src.push_back(c);
  for (const Cycle& c : generated(cfg, CycleKind::AllLocked, inputs / 3 + 1, 0x1c08)) src.push_back(c);
  std::vector<Cycle> out;
  for (Cycle c : src) {
    if (static_cast<int>(out.size()) + 2 > 2 * inputs) break;
    c.compensate = true;
    out.push_back(c);
    c.compensate = false;
    out.push_back(c);
  }
  return out;
}

struct CaseDef {
  const char* name;
  const char* what;
};

constexpr std::array<CaseDef, 18> kCases = {{
    {"empty", "the region without ik_step (harness instructions, subtracted)"},
    {"nominal", "bench nominal set (BM_IkCycle_Nominal's inputs)"},
    {"near_singular", "bench near-singular set (BM_IkCycle_NearSingular's; 1 in 5 exact)"},
    {"singular_exact", "elbow stretched / wrist straight / both, exactly"},
    {"singular_near", "elbow / wrist / both within 1e-12 .. 1e-3 rad"},
    {"radial_R_to_0", "head on or near the base axis (adversarial generator)"},
    {"pitch_90", "head pitch at or near -90 deg (adversarial generator)"},
    {"locked", "bench locked set (BM_IkCycle_Locked's): joints driven into their limits"},
    {"all_locked", "every joint next to a limit, driven into it (adversarial generator)"},
    {"some_locked", "a random subset locked, graded distances: several eq. (10) passes"},
    {"max_scaling", "reference 1e3 / 1e300 away, full-speed previous command"},
    {"random_full_range", "q uniform over the whole joint range (adversarial generator)"},
    {"reject_q_nonfinite", "NaN/Inf in the measured q: rejected, braking path"},
    {"reject_ref_nonfinite", "NaN/Inf in r_d or its rate: rejected, last reference held"},
    {"reject_u_prev", "previous command NaN/Inf or 3x qd_max: treated as clamped"},
    {"q_out_of_range", "measured q 1e-4 .. 0.1 rad outside its limits"},
    {"adversarial", "the timing test's mix of all generator kinds, both policies, comp. on/off"},
    {"pass_cost", "locked inputs in pairs, eq. (10) compensation on then off: cost per pass"},
}};

std::vector<Cycle> make_case(const core::ControllerConfig& cfg, const std::string& name, int n) {
  if (name == "empty" || name == "nominal") return from_cases(cfg, cms::bench::ik_cases(cfg, Set::Nominal, n, 11));
  if (name == "near_singular") return from_cases(cfg, cms::bench::ik_cases(cfg, Set::NearSingular, n, 12));
  if (name == "singular_exact") return singular(cfg, n, true);
  if (name == "singular_near") return singular(cfg, n, false);
  if (name == "radial_R_to_0") return generated(cfg, CycleKind::RadialSingular, n, 0x1c01);
  if (name == "pitch_90") return generated(cfg, CycleKind::PitchSingular, n, 0x1c02);
  if (name == "locked") return from_cases(cfg, cms::bench::ik_cases(cfg, Set::Locked, n, 13));
  if (name == "all_locked") return generated(cfg, CycleKind::AllLocked, n, 0x1c03);
  if (name == "some_locked") return generated(cfg, CycleKind::SomeLocked, n, 0x1c04);
  if (name == "max_scaling") return generated(cfg, CycleKind::MaxScaling, n, 0x1c05);
  if (name == "random_full_range") return generated(cfg, CycleKind::RandomFullRange, n, 0x1c06);
  if (name == "reject_q_nonfinite") return rejected(cfg, n, Bad::Measurement);
  if (name == "reject_ref_nonfinite") return rejected(cfg, n, Bad::Reference);
  if (name == "reject_u_prev") return rejected(cfg, n, Bad::PrevCommand);
  if (name == "q_out_of_range") return out_of_range(cfg, n);
  if (name == "adversarial") return generated(cfg, CycleKind::kCount, n, 0x7117'0001ULL);
  if (name == "pass_cost") return pass_cost_pairs(cfg, n);
  return {};
}

volatile double g_sink = 0.0;

const char* scale_case_name(core::ScaleCase c) noexcept {
  switch (c) {
    case core::ScaleCase::Inside:
      return "inside";
    case core::ScaleCase::Uniform:
      return "uniform";
    case core::ScaleCase::Increment:
      return "increment";
  }
  return "?";
}

}  // namespace

int main(int argc, char** argv) {
  std::string name;
  int n = 100;
  for (int i = 1; i < argc; ++i) {
    const bool has_value = i + 1 < argc;
    if (std::strcmp(argv[i], "--list") == 0) {
      for (const CaseDef& c : kCases) std::printf("%-22s %s\n", c.name, c.what);
      return 0;
    }
    if (std::strcmp(argv[i], "--case") == 0 && has_value) {
      name = argv[++i];
    } else if (std::strcmp(argv[i], "--cycles") == 0 && has_value) {
      n = std::atoi(argv[++i]);
    } else {
      std::fprintf(stderr, "cms_insn_count: unknown argument '%s' (usage: --case NAME [--cycles N] | --list)\n",
                   argv[i]);
      return 2;
    }
  }
  const core::ControllerConfig base = core::paper_default();
  const std::vector<Cycle> cycles = make_case(base, name, n);
  if (cycles.empty() || n < 1) {
    std::fprintf(stderr, "cms_insn_count: no cycles for case '%s' with --cycles %d (--list names the cases)\n",
                 name.c_str(), n);
    return 2;
  }
  const bool run = name != "empty";
  std::vector<core::ControllerConfig> cfgs(cycles.size(), base);
  for (std::size_t k = 0; k < cycles.size(); ++k) {
    cfgs[k].ik.scaling = cycles[k].policy;
    cfgs[k].ik.compensate_locked = cycles[k].compensate;
  }
  {
    core::IkState st = cycles.front().state;
    g_sink = g_sink + core::ik_step(cfgs.front(), cycles.front().in, st).u_rad_s(0);  // warm-up
  }
  core::IkOutput out{};
  out.u_rad_s.setZero();  // Eigen leaves it uninitialised (the empty case never writes it)
  for (std::size_t k = 0; k < cycles.size(); ++k) {
    core::IkState st = cycles[k].state;
    cms_insn_mark();
    CMS_COLLECT_TOGGLE();
    if (run) out = core::ik_step(cfgs[k], cycles[k].in, st);
    CMS_COLLECT_TOGGLE();
    cms_insn_mark();
    CMS_COLLECT_DUMP();
    g_sink = g_sink + out.u_rad_s(0);
    std::printf("cycle %zu passes %d locked 0x%02x status %u policy %s compensate %d scale %s\n", k,
                out.diag.lock_passes, static_cast<unsigned>(out.diag.locked), static_cast<unsigned>(out.diag.status),
                cycles[k].policy == core::ScalingPolicy::ClosestPoint ? "closest" : "increment",
                cycles[k].compensate ? 1 : 0, scale_case_name(out.diag.scale_case));
  }
  return 0;
}
