#!/usr/bin/env python3
"""Checks a `candump -L` trace of a cms-ik CAN run against ../shared/design/can-protocol.md.

Reads the trace (what was on the wire, independent of the controller's own log) and checks:
  --cyclic        the cyclic phase (first to last SYNC) has per SYNC period exactly one SYNC, one
                  TPDO1 and one RPDO1 per node, heartbeats only at their period, nothing else
  --limits CFG    every RPDO1 target is inside the joint limits and no step between successive
                  targets of a node exceeds Ts * qd_max (CFG: `cms-ik config --dump` JSON)
  --no-target-after-fault   no RPDO1 with controlword 0x000F after the first EMCY or quick stop
Prints what it found; exit 1 with the reasons when a check fails, 2 on bad input.
"""
import argparse
import json
import re
import sys

LINE = re.compile(r"^\((\d+\.\d+)\)\s+(\S+)\s+([0-9A-Fa-f]{3,8})#([0-9A-Fa-f]*)$")
NODES = range(1, 7)


def parse(path):
    frames = []
    with open(path) as f:
        for n, line in enumerate(f, 1):
            line = line.strip()
            if not line:
                continue
            if line.startswith("DROPCOUNT"):  # candump -d: its socket lost frames
                sys.exit(f"{path}:{n}: the capture lost frames ({line}); the trace cannot be checked")
            m = LINE.match(line)
            if not m:
                sys.exit(f"{path}:{n}: not a candump -L line: {line!r}")
            t, _, ident, data = m.groups()
            if len(ident) > 3:  # extended identifier: never ours (noise tests send them)
                frames.append((float(t), -1, bytes.fromhex(data)))
                continue
            frames.append((float(t), int(ident, 16), bytes.fromhex(data)))
    return frames


def kind(cob, base):
    if cob == 0x000:
        return ("nmt", 0)
    if cob == 0x080:
        return ("sync", 0)
    for name, fc in (("emcy", 0x080), ("tpdo", 0x180), ("rpdo", 0x200), ("sdo_tx", 0x580), ("sdo_rx", 0x600),
                     ("hb", 0x700)):
        n = cob - fc
        if base <= n < base + 6:
            return (name, n - base + 1)
    if cob == 0x77F:
        return ("hb", 127)
    return ("other", cob)


def cyclic_end(frames, base):
    """Index of the first frame of the normal stop (RPDO1 0x0007 after operation enabled), or len."""
    enabled = False
    for i, (_, cob, data) in enumerate(frames):
        k, _ = kind(cob, base)
        if k == "rpdo" and len(data) == 6:
            cw = int.from_bytes(data[0:2], "little")
            if cw == 0x000F:
                enabled = True
            elif enabled and cw in (0x0007, 0x0006):
                return i
    return len(frames)


def check_cyclic(frames, base, period_s, hb_period_s, problems, report):
    # The cyclic phase: from the first SYNC to the normal stop's first controlword (the stop
    # sequence, protocol "Start-up and shut-down", has its own SYNCs).
    frames = frames[:cyclic_end(frames, base)]
    syncs = [i for i, (_, c, _) in enumerate(frames) if c == 0x080]
    if len(syncs) < 2:
        problems.append(f"only {len(syncs)} SYNC frames in the trace")
        return
    bad_periods = 0
    first_bad = None
    for a, b in zip(syncs, syncs[1:]):
        seen = {"tpdo": [], "rpdo": []}
        others = []
        for t, cob, data in frames[a + 1:b]:
            k, n = kind(cob, base)
            if k in seen:
                seen[k].append(n)
            elif k == "hb":
                pass
            else:
                others.append(f"{cob:03X}" if cob >= 0 else "extended")
        ok = sorted(seen["tpdo"]) == list(NODES) and sorted(seen["rpdo"]) == list(NODES)
        # Unrelated (noise) traffic is not ours to judge; protocol frames other than these are.
        ours = [o for o in others if o != "extended" and kind(int(o, 16), base)[0] != "other"]
        if not ok or ours:
            bad_periods += 1
            if first_bad is None:
                first_bad = (f"period after SYNC at {frames[a][0]:.6f}: TPDO nodes {sorted(seen['tpdo'])}, "
                             f"RPDO nodes {sorted(seen['rpdo'])}, other protocol frames {ours}")
    dts = [frames[b][0] - frames[a][0] for a, b in zip(syncs, syncs[1:])]
    dts_sorted = sorted(dts)
    median = dts_sorted[len(dts) // 2]
    report.append(f"cyclic: {len(syncs)} SYNC, period median {median * 1e3:.3f} ms, "
                  f"min {dts_sorted[0] * 1e3:.3f} ms, max {dts_sorted[-1] * 1e3:.3f} ms; "
                  f"{len(syncs) - 1 - bad_periods} of {len(syncs) - 1} periods with exactly 6 TPDO1 + 6 RPDO1")
    if abs(median - period_s) > 0.1 * period_s:
        problems.append(f"SYNC period median {median * 1e3:.3f} ms, expected {period_s * 1e3:.1f} ms")
    if bad_periods:
        problems.append(f"{bad_periods} SYNC periods without exactly one TPDO1 and one RPDO1 per node "
                        f"or with other protocol frames; first: {first_bad}")
    # Heartbeats inside the cyclic phase, per producer.
    t0, t1 = frames[syncs[0]][0], frames[syncs[-1]][0]
    for node in list(NODES) + [127]:
        cob = 0x77F if node == 127 else 0x700 + base + node - 1
        ts = [t for t, c, _ in frames if c == cob and t0 <= t <= t1]
        if len(ts) < 2:
            problems.append(f"node {node}: {len(ts)} heartbeats in the cyclic phase ({t1 - t0:.1f} s)")
            continue
        gaps = [b - a for a, b in zip(ts, ts[1:])]
        g = sorted(gaps)
        report.append(f"heartbeat node {node}: {len(ts)}, period median {g[len(g) // 2] * 1e3:.1f} ms, "
                      f"max {g[-1] * 1e3:.1f} ms")
        if abs(g[len(g) // 2] - hb_period_s) > 0.2 * hb_period_s:
            problems.append(f"node {node}: heartbeat period median {g[len(g) // 2] * 1e3:.1f} ms, "
                            f"expected {hb_period_s * 1e3:.0f} ms")


def check_limits(frames, base, cfg, problems, report, tol_rad):
    robot, cd, ik = cfg["robot"], cfg["can_drive"], cfg["ik"]
    qmin, qmax, qd = robot["q_min_rad"], robot["q_max_rad"], robot["qd_max_rad_s"]
    ts = ik["Ts_s"]
    last = {}
    n_targets = 0
    worst_speed = [0.0] * 6
    for t, cob, data in frames:
        k, node = kind(cob, base)
        if k != "rpdo":
            continue
        if len(data) != 6:
            problems.append(f"RPDO1 of node {node} at {t:.6f} has {len(data)} bytes, expected 6")
            continue
        j = node - 1
        counts = int.from_bytes(data[2:6], "little", signed=True)
        q = cd["sign"][j] * (counts - cd["zero_offset_counts"][j]) / cd["counts_per_rad"][j]
        n_targets += 1
        if not (qmin[j] - tol_rad <= q <= qmax[j] + tol_rad):
            problems.append(f"node {node}: target {q:.9f} rad at {t:.6f} outside [{qmin[j]:.9f}, {qmax[j]:.9f}]")
        if j in last:
            speed = abs(q - last[j]) / ts
            worst_speed[j] = max(worst_speed[j], speed)
            if speed > qd[j] * (1 + 1e-9) + tol_rad / ts:
                problems.append(f"node {node}: target step {q - last[j]:.9f} rad at {t:.6f} is "
                                f"{speed:.6f} rad/s, beyond qd_max {qd[j]:.6f}")
        last[j] = q
    report.append(f"limits: {n_targets} RPDO1 targets, all within the joint limits; max step speed per joint "
                  + ", ".join(f"{worst_speed[j] / qd[j] * 100:.1f} %" for j in range(6)) + " of qd_max"
                  if not problems else f"limits: {n_targets} RPDO1 targets checked")


def check_after_fault(frames, base, problems, report):
    """No RPDO1 'enable operation' after the quick stop; after an EMCY at most the rest of the
    cycle in flight (until the next SYNC), since the master sees the EMCY at its next read."""
    emcy_t = None
    quick_t = None
    sync_after_emcy = False
    for t, cob, data in frames:
        k, node = kind(cob, base)
        if k == "emcy" and emcy_t is None and len(data) >= 2 and int.from_bytes(data[0:2], "little") != 0:
            emcy_t = t
            continue
        if k == "sync" and emcy_t is not None:
            sync_after_emcy = True
        if k != "rpdo" or len(data) != 6:
            continue
        cw = int.from_bytes(data[0:2], "little")
        if cw == 0x0002 and quick_t is None:
            quick_t = t
        if cw == 0x000F and (quick_t is not None or sync_after_emcy):
            problems.append(f"node {node}: RPDO1 with controlword 0x000F at {t:.6f}, after the "
                            + ("quick stop" if quick_t is not None else "EMCY and a further SYNC"))
            return
    if emcy_t is None and quick_t is None:
        report.append("after fault: no EMCY or quick stop in the trace")
    else:
        report.append("after fault: " + (f"EMCY at {emcy_t:.6f}; " if emcy_t else "")
                      + (f"quick stop at {quick_t:.6f}; " if quick_t else "no quick stop; ")
                      + "no operation-enabled target after it")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("trace")
    ap.add_argument("--node-base", type=int, default=1)
    ap.add_argument("--cyclic", action="store_true")
    ap.add_argument("--limits", metavar="CONFIG_JSON")
    ap.add_argument("--no-target-after-fault", action="store_true")
    ap.add_argument("--period-ms", type=float, default=12.0)
    ap.add_argument("--heartbeat-ms", type=float, default=100.0)
    ap.add_argument("--tolerance-rad", type=float, default=1e-6, help="one count plus rounding (default 1e-6)")
    a = ap.parse_args()
    frames = parse(a.trace)
    problems, report = [], []
    report.append(f"trace: {len(frames)} frames over {frames[-1][0] - frames[0][0]:.2f} s" if frames else "trace: empty")
    if not frames:
        problems.append("the trace is empty")
    else:
        if a.cyclic:
            check_cyclic(frames, a.node_base, a.period_ms / 1e3, a.heartbeat_ms / 1e3, problems, report)
        if a.limits:
            with open(a.limits) as f:
                check_limits(frames, a.node_base, json.load(f), problems, report, a.tolerance_rad)
        if a.no_target_after_fault:
            check_after_fault(frames, a.node_base, problems, report)
    for r in report:
        print(r)
    for p in problems:
        print("FAIL:", p)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
