#!/bin/bash
# Smoke test of the vcan environment end to end: candump -L captures a frame cansend puts on
# vcan0; the job runs in the submitter's cwd and environment and starts background processes.
# Usage (under vcan-env.sh run): smoke_candump.sh EXPECTED_CWD
set -uo pipefail
fail() { echo "smoke_candump: $*" >&2; exit 1; }

[ "$PWD" = "$1" ] || fail "job runs in '$PWD', expected the submitter's cwd '$1'"
[ "${VCAN_SMOKE_TOKEN:-}" = "from ctest's ENVIRONMENT 'quoted' \$x" ] ||
  fail "job environment lost VCAN_SMOKE_TOKEN (got '${VCAN_SMOKE_TOKEN:-}')"

out=$(mktemp) || fail "mktemp"
trap 'rm -f "$out"' EXIT
candump -L -n 1 vcan0 > "$out" 2>&1 &
dump=$!
# candump takes a moment to bind its socket: resend until it has one frame (-n 1: it exits).
for _ in $(seq 50); do
  cansend vcan0 123#DEADBEEF || fail "cansend failed"
  sleep 0.1
  kill -0 "$dump" 2>/dev/null || break
done
if kill -0 "$dump" 2>/dev/null; then
  kill "$dump"
  fail "candump saw no frame on vcan0 within 5 s"
fi
wait "$dump" || fail "candump failed: $(cat "$out")"
line=$(cat "$out")
# candump -L: "(seconds.micro) iface id#data", the log format canplayer and the tests read.
[[ $line =~ ^\([0-9]+\.[0-9]{6}\)\ vcan0\ 123#DEADBEEF$ ]] || fail "unexpected candump -L line: '$line'"
echo "smoke_candump: ok: $line"
