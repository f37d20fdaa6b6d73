#!/usr/bin/env bash
# One command: install what is missing, build (Release), run the default test set.
# Default set = every ctest label except `bench` and `soak`.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
tools/setup-deps.sh
cmake --preset release
cmake --build --preset release -j "$(nproc)"
ctest --preset default
