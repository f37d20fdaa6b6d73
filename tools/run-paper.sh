#!/usr/bin/env bash
# One command: install what is missing, build, and run the paper's Section V
# experiment in real time on the simulated drive (12 ms loop, absolute deadlines).
# Writes out/paper-sec5.csv (log), out/paper-sec5.json (summary) and out/paper-sec5-fig{5,6,7}.png.
# Extra arguments go to `cms-ik run` (e.g. --delay 0 for the paper's ideal model (1), --realtime).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
tools/setup-deps.sh
cmake --preset release >/dev/null
cmake --build --preset release -j "$(nproc)" --target cms-ik
mkdir -p out
# The simulated drive at the robot's 0.04 s plant delay (the default), the Smith predictor on.
build/release/firmware/cms-ik run --drive sim --scenario paper-sec5 \
  --log out/paper-sec5.csv --summary out/paper-sec5.json "$@"
/usr/bin/python3 tools/plot_log.py out/paper-sec5.csv --out out --prefix paper-sec5 --summary out/paper-sec5.json
echo "figures: out/paper-sec5-fig5.png out/paper-sec5-fig6.png out/paper-sec5-fig7.png"
