// Entry point of cms_bench: the self-checks (KDL chain = our kinematics, SVD accuracy), then
// Google Benchmark. `cms_bench --self-check` runs the checks only (ctest label bench).
#include "bench_kdl.hpp"
#include "bench_svd.hpp"

#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstring>

namespace {

bool self_check() {
  using namespace cms::bench;
  const KdlCheck k = kdl_self_check(cms::core::paper_default());
  std::printf("self-check: KDL chain vs cms kinematics on %d configurations (%d at the pitch bound skipped): "
              "max |dJ|/max|J| = %.2e, max |dp| = %.2e m (limit 1e-12): %s\n",
              k.configurations, k.skipped_pitch_singular, k.max_jacobian_error, k.max_position_error_m,
              k.ok() ? "OK" : "FAIL");
  const auto acc = svd_accuracy();
  const char* names[] = {"hand-rolled", "Eigen JacobiSVD", "Eigen BDCSVD"};
  bool svd_ok = true;
  for (std::size_t i = 0; i < acc.size(); ++i) {
    std::printf("self-check: SVD accuracy %-15s on %d Jacobians: residual %.2e, orthogonality %.2e, "
                "sigma %.2e (relative to ||J||)\n",
                names[i], acc[i].matrices, acc[i].residual, acc[i].orthogonality, acc[i].sigma);
    svd_ok = svd_ok && acc[i].residual <= 1e-12 && acc[i].orthogonality <= 1e-12 && acc[i].sigma <= 1e-12;
  }
  std::fflush(stdout);
  return k.ok() && svd_ok;
}

}  // namespace

int main(int argc, char** argv) {
  const bool only_check = argc > 1 && std::strcmp(argv[1], "--self-check") == 0;
  if (!self_check()) return 1;
  if (only_check) return 0;
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 2;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
