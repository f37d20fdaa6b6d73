#!/usr/bin/env bash
# One command: install what is missing, build (Release), run the default test set, on the host
# and cross-built for aarch64 and armhf under qemu. Default set = every label but `bench`, `soak`.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
tools/setup-deps.sh
cmake --preset release
cmake --build --preset release -j "$(nproc)"
ctest --preset default
echo "test.sh: host build and tests done at ${SECONDS} s"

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
