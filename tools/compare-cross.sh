#!/usr/bin/env bash
# Runs `cms-ik simulate` on the Section V scenario with the host build and with a cross build
# under qemu-user, and checks that the joint trajectories agree (max |dq| <= 1e-9 rad).
#
# Usage: tools/compare-cross.sh --host HOST_CMS_IK --target TARGET_CMS_IK --emulator "qemu-aarch64 -L /usr/aarch64-linux-gnu"
#                               [--out DIR] [--scenario NAME] [--tol RAD]
# Prints max |dq|, max |du|, whether the logs are byte-identical and where they first differ.
# Exit 0 when the q columns agree within the tolerance and the discrete columns (scale_case,
# locked_mask, status, lock_passes) are equal on every row; 1 otherwise.
set -euo pipefail

host="" target="" emulator="" out="" scenario="paper-sec5" tol="1e-9"
while [ $# -gt 0 ]; do
  case "$1" in
    --host) host="$2"; shift 2 ;;
    --target) target="$2"; shift 2 ;;
    --emulator) emulator="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    --scenario) scenario="$2"; shift 2 ;;
    --tol) tol="$2"; shift 2 ;;
    *) echo "compare-cross: unknown argument '$1'" >&2; exit 2 ;;
  esac
done
[ -n "$host" ] && [ -n "$target" ] && [ -n "$emulator" ] || {
  echo "compare-cross: --host, --target and --emulator are required" >&2; exit 2; }
[ -x "$host" ] || {
  echo "compare-cross: host cms-ik '$host' not found: build the host first (cmake --preset release && cmake --build --preset release)" >&2
  exit 1; }
[ -x "$target" ] || { echo "compare-cross: target cms-ik '$target' not found" >&2; exit 1; }
[ -n "$out" ] || out="$(mktemp -d)"
mkdir -p "$out"

read -ra emu <<< "$emulator"
"$host" simulate --scenario "$scenario" --log "$out/host.csv" --summary "$out/host.json" --quiet
"${emu[@]}" "$target" simulate --scenario "$scenario" --log "$out/target.csv" --summary "$out/target.json" --quiet

if cmp -s "$out/host.csv" "$out/target.csv"; then identical=yes; else identical=no; fi

# Columns by header name, so a column added to the log format does not shift the check.
awk -F, -v tol="$tol" -v identical="$identical" -v emu="${emu[0]}" '
  BEGIN { maxq = 0; maxu = 0; rowq = 0; discrete = ""; first = "" }
  function abs(x) { return x < 0 ? -x : x }
  FNR == 1 {
    for (i = 1; i <= NF; ++i) {
      if ($i ~ /^q[1-6]_rad$/) isq[i] = 1
      if ($i ~ /^u[1-6]_rad_s$/) isu[i] = 1
      if ($i == "scale_case" || $i == "locked_mask" || $i == "status" || $i == "lock_passes") isd[i] = 1
    }
    next
  }
  NR == FNR { host[FNR] = $0; nhost = FNR; next }
  {
    ntarget = FNR
    if (!(FNR in host)) next
    split(host[FNR], h, ",")
    for (i = 1; i <= NF; ++i) {
      d = abs(h[i] - $i)
      if (i in isq && d > maxq) { maxq = d; rowq = FNR - 2 }
      if (i in isu && d > maxu) maxu = d
      if (i in isd && h[i] != $i && discrete == "") discrete = FNR - 2
      if (h[i] != $i && first == "") first = FNR - 2
    }
  }
  END {
    printf "compare-cross: %s vs host, %d / %d cycles: max |dq| = %.3g rad (cycle %d), max |du| = %.3g rad/s, byte-identical log: %s", \
           emu, ntarget - 1, nhost - 1, maxq, rowq, maxu, identical
    if (first != "") printf " (first difference in cycle %d)", first
    printf "\n"
    ok = (nhost == ntarget) && (maxq <= tol + 0) && discrete == ""
    if (nhost != ntarget) print "compare-cross: FAIL: the logs have different lengths"
    if (discrete != "") printf "compare-cross: FAIL: discrete columns differ from cycle %d on\n", discrete
    if (maxq > tol + 0) printf "compare-cross: FAIL: max |dq| above %s rad\n", tol
    exit ok ? 0 : 1
  }' "$out/host.csv" "$out/target.csv"
