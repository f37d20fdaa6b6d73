#!/usr/bin/env bash
# One command: install what is missing, build (Release), run the default test set, on the host
# and cross-built for aarch64 and armhf under qemu, and build bench/ and run it briefly.
# Default set = every label but `bench`, `soak`.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
tools/setup-deps.sh
cmake --preset release
cmake --build --preset release -j "$(nproc)"
ctest --preset default
echo "test.sh: host build and tests done at ${SECONDS} s"

# bench/ builds and runs briefly (tools/bench.sh makes the full run for docs/PERFORMANCE.md), so a
# broken benchmark, WCET run or instruction count fails CI: the self-checks (KDL chain = our
# kinematics, SVD accuracy), every benchmark once, a short WCET run, and the x86-64 instruction
# counts, whose callgrind and qemu-plugin figures must agree cycle for cycle.
cmake --preset bench
cmake --build --preset bench
build/bench/bench/cms_bench --self-check
build/bench/bench/cms_bench --benchmark_min_time=0.01 --benchmark_repetitions=1
build/bench/bench/cms_wcet --cycles 20000 --cold-seconds 1 --evict-mb 16
CMS_INSN_TARGETS="" CMS_INSN_CYCLES=40 CMS_INSN_ADV_CYCLES=400 tools/instruction-counts.sh build/bench/insn-ci.json
echo "test.sh: bench build and brief runs done at ${SECONDS} s"

# The same tests built for the ARM targets and run under qemu-user (toolchains/, presets aarch64
# and armhf; test_cli-like tests that start host processes are not registered there, and
# cross_sec5_matches_host compares the target's Section V run with the host's above).
# CMS_CROSS_TARGETS="" skips them for a quick local run; CI runs both.
for target in ${CMS_CROSS_TARGETS-aarch64 armhf}; do
  cmake --preset "$target"
  cmake --build --preset "$target" -j "$(nproc)"
  ctest --preset "$target"
  echo "test.sh: $target build and tests done at ${SECONDS} s"
done
