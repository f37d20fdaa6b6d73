#!/usr/bin/env bash
# Builds bench/ (preset bench: Release, -DCMS_BUILD_BENCH=ON, in build/bench/), runs the benchmarks,
# the WCET run and the instruction counts (tools/instruction-counts.sh: x86-64 under callgrind,
# aarch64 under qemu) on this machine in one go, prints the table and writes docs/PERFORMANCE.md.
# Not a test.
#
# Environment: CMS_BENCH_REPS (repetitions per benchmark, default 10; the table shows medians),
# CMS_WCET_CYCLES (hot-cache cycles, default 1000000), CMS_WCET_COLD_S (cold-cache budget in s,
# default 60), and those of tools/instruction-counts.sh (CMS_INSN_*). The timed programs are
# pinned to the last CPU; run it on an otherwise idle machine (the counts do not depend on it).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
tools/setup-deps.sh

build=build/bench
out="$build/results"
cmake --preset bench >/dev/null
cmake --build --preset bench
mkdir -p "$out"
# The machine may be shared: the load at the start of each phase goes into the report.
load() { echo "$1 $(cut -d' ' -f1-3 /proc/loadavg | sed 's/ / \/ /g')" >>"$out/loads.txt"; }
: >"$out/loads.txt"

cpu=$(( $(nproc) - 1 ))
# Repetitions of all benchmarks are interleaved at random, so a change of machine load during
# the run affects every benchmark alike instead of biasing the ratios.
load cms_bench
echo "== cms_bench (pinned to CPU $cpu, ${CMS_BENCH_REPS:-10} repetitions, interleaved)"
taskset -c "$cpu" "$build/bench/cms_bench" \
  --benchmark_repetitions="${CMS_BENCH_REPS:-10}" --benchmark_min_time=0.2 \
  --benchmark_report_aggregates_only=true --benchmark_enable_random_interleaving=true \
  --benchmark_out="$out/bench.json" --benchmark_out_format=json | tee "$out/bench.txt"

load cms_wcet
echo "== cms_wcet"
"$build/bench/cms_wcet" --cycles "${CMS_WCET_CYCLES:-1000000}" --cold-seconds "${CMS_WCET_COLD_S:-60}" \
  --json "$out/wcet.json" | tee "$out/wcet.txt"

load counts
echo "== instruction counts"
tools/instruction-counts.sh "$out/insn.json" | tee "$out/insn.txt"

python3 tools/bench_report.py --bench "$out/bench.json" --bench-log "$out/bench.txt" \
  --wcet "$out/wcet.json" --insn "$out/insn.json" --loads "$out/loads.txt" --cache "$build/CMakeCache.txt" --out docs/PERFORMANCE.md
echo "bench: wrote docs/PERFORMANCE.md"
