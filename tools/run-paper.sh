#!/usr/bin/env bash
# One command: install what is missing, build, and run the paper's Section V
# experiment offline; writes out/paper-sec5.csv (log) and out/paper-sec5.json (summary).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
tools/setup-deps.sh
cmake --preset release >/dev/null
cmake --build --preset release -j "$(nproc)" --target cms-ik
mkdir -p out
build/release/firmware/cms-ik simulate --scenario paper-sec5 \
  --log out/paper-sec5.csv --summary out/paper-sec5.json "$@"
