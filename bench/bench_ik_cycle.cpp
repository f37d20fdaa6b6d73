// BM_IkCycle_*: the whole ik_step (FK, J, the SVDs of eq. 5 and of J, Fig. 3 scaling, locking,
// eq. 10 compensation) on the seeded cycle inputs that BM_Kdl_* also use (same configurations).
#include "bench_data.hpp"

#include <benchmark/benchmark.h>

#include <cstddef>

namespace cms::bench {
namespace {

constexpr int kCases = 512;

std::uint64_t seed_of(Set set) {
  switch (set) {
    case Set::Nominal:
      return 11;
    case Set::NearSingular:
      return 12;
    case Set::Locked:
      return 13;
  }
  return 0;
}

void run(benchmark::State& state, Set set) {
  const core::ControllerConfig cfg = core::paper_default();
  const std::vector<IkCase> cases = ik_cases(cfg, set, kCases, seed_of(set));
  // What the set exercises, for the report: share of cycles with a lock, mean eq. (10) passes.
  double locked = 0.0;
  double passes = 0.0;
  double scaled = 0.0;
  for (const IkCase& c : cases) {
    core::IkState st = c.state;
    const core::IkDiagnostics d = core::ik_step(cfg, c.in, st).diag;
    locked += d.locked != 0 ? 1.0 : 0.0;
    passes += d.lock_passes;
    scaled += d.scale_case != core::ScaleCase::Inside ? 1.0 : 0.0;
  }
  std::size_t i = 0;
  for (auto _ : state) {
    core::IkState st = cases[i].state;
    core::IkOutput out = core::ik_step(cfg, cases[i].in, st);
    benchmark::DoNotOptimize(out);
    i = (i + 1 == cases.size()) ? 0 : i + 1;
  }
  const auto n = static_cast<double>(cases.size());
  state.counters["locked_share"] = locked / n;
  state.counters["lock_passes"] = passes / n;
  state.counters["scaled_share"] = scaled / n;
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}

void BM_IkCycle_Nominal(benchmark::State& state) { run(state, Set::Nominal); }
void BM_IkCycle_NearSingular(benchmark::State& state) { run(state, Set::NearSingular); }
void BM_IkCycle_Locked(benchmark::State& state) { run(state, Set::Locked); }

}  // namespace

BENCHMARK(BM_IkCycle_Nominal);
BENCHMARK(BM_IkCycle_NearSingular);
BENCHMARK(BM_IkCycle_Locked);

}  // namespace cms::bench
