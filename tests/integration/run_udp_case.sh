#!/usr/bin/env bash
# One streamed run on the simulated drive: tools/send_reference.py feeds `cms-ik run --drive sim
# --udp` over loopback, then tests/can/stream_check.py --no-trace checks the log and summary.
#
# run_udp_case.sh --out DIR --cms-ik EXE --run-args "ARGS" --sender "ARGS" --check "ARGS"
#   @PORT@ in --run-args and --sender is a loopback UDP port nobody holds. The sender's arguments
#   follow send_reference.py; it starts once cms-ik is started and waits for its receiver.
#   DIR gets run.csv, summary.json, config.json, run.out, run.err, sender.out.
# Exit status: 0 when cms-ik exited 0 and every check passed, 1 otherwise, 2 for bad usage.
set -uo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
root=$(cd "$here/../.." && pwd)
out="" cms_ik="" run_args="" sender_args="" check_args=""
while [ $# -gt 0 ]; do
  case "$1" in
    --out) out="$2"; shift 2 ;;
    --cms-ik) cms_ik="$2"; shift 2 ;;
    --run-args) run_args="$2"; shift 2 ;;
    --sender) sender_args="$2"; shift 2 ;;
    --check) check_args="$2"; shift 2 ;;
    *) echo "run_udp_case: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
for v in out cms_ik; do
  [ -n "${!v}" ] || { echo "run_udp_case: --${v//_/-} is required" >&2; exit 2; }
done
rm -rf "$out" && mkdir -p "$out" || exit 1

# A port bound and released just now (UDP has no TIME_WAIT).
port=$(/usr/bin/python3 -c 'import socket; s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])') || exit 1
run_args=${run_args//@PORT@/$port}
sender_args=${sender_args//@PORT@/$port}

"$cms_ik" config --dump > "$out/config.json" || { echo "FAIL: cms-ik config --dump"; exit 1; }
# shellcheck disable=SC2086
"$cms_ik" run --drive sim $run_args --log "$out/run.csv" --summary "$out/summary.json" \
  > "$out/run.out" 2> "$out/run.err" &
run_pid=$!
# shellcheck disable=SC2086
/usr/bin/python3 "$root/tools/send_reference.py" $sender_args > "$out/sender.out" 2>&1 &
sender_pid=$!
wait "$run_pid"
rc=$?
kill "$sender_pid" 2>/dev/null
wait "$sender_pid" 2>/dev/null

echo "--- cms-ik run (exit $rc) stdout"; cat "$out/run.out"
echo "--- stderr"; cat "$out/run.err"
echo "--- sender"; cat "$out/sender.out"
echo "---"
fail=0
[ "$rc" = 0 ] || { echo "FAIL: cms-ik run exited $rc, expected 0"; fail=1; }
# shellcheck disable=SC2086
/usr/bin/python3 "$root/tests/can/stream_check.py" "$out" --no-trace $check_args || fail=1
exit "$fail"
