#!/usr/bin/env python3
"""Compares the joint trajectory of two cms-ik run logs (e.g. --drive can against --drive sim).

Rows are matched by t_s. Compared: q1..q6_rad of every cycle up to the first cycle in either log
where a frame was missed or time was lost (meas_predicted_mask != 0, meas_valid_mask != 63,
overrun != 0), because from there on the two runs legitimately diverge. Fails if max |dq| over
the compared cycles exceeds --tol, or if fewer than --min-share of the reference run's cycles
could be compared.
"""
import argparse
import csv
import sys


def load(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        sys.exit(f"{path}: no rows")
    return rows


def disturbed(r):
    return (int(r.get("meas_predicted_mask", "0") or 0) != 0 or int(r.get("meas_valid_mask", "63") or 0) != 63
            or int(r.get("overrun", "0") or 0) != 0)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run")
    ap.add_argument("reference")
    ap.add_argument("--tol", type=float, default=1e-5)
    ap.add_argument("--min-share", type=float, default=0.95)
    ap.add_argument("--until", type=float, default=None, help="compare only t_s <= this")
    ap.add_argument("--replayed", action="store_true",
                    help="the reference replays the run's schedule (can_replay): compare every cycle")
    a = ap.parse_args()
    run, ref = load(a.run), load(a.reference)
    ref_by_t = {round(float(r["t_s"]), 6): r for r in ref}
    compared, worst, worst_t, worst_j, stop_why = 0, 0.0, None, None, None
    for r in run:
        t = round(float(r["t_s"]), 6)
        if a.until is not None and t > a.until:
            break
        o = ref_by_t.get(t)
        if o is None:
            stop_why = f"t = {t} s is not in the reference log (cycle skipped there)"
            break
        if not a.replayed and (disturbed(r) or disturbed(o)):
            stop_why = f"t = {t} s: a frame was missed or a deadline overrun ({'run' if disturbed(r) else 'reference'})"
            break
        for j in range(1, 7):
            d = abs(float(r[f"q{j}_rad"]) - float(o[f"q{j}_rad"]))
            if d > worst:
                worst, worst_t, worst_j = d, t, j
        compared += 1
    if a.replayed and compared != len(run):
        print(f"FAIL: the replay has {len(ref)} cycles, the run {len(run)}: schedules differ")
        return 1
    total = len(ref) if a.until is None else sum(1 for r in ref if float(r["t_s"]) <= a.until)
    print(f"compared {compared} of {total} cycles; max |dq| = {worst:.3e} rad"
          + (f" (A{worst_j} at t = {worst_t} s)" if worst_t is not None else "")
          + (f"; stopped at {stop_why}" if stop_why else ""))
    ok = True
    if worst > a.tol:
        print(f"FAIL: max |dq| {worst:.3e} rad > {a.tol:.1e}")
        ok = False
    if compared < a.min_share * total:
        print(f"FAIL: only {compared} of {total} cycles comparable (< {a.min_share:.0%})")
        ok = False
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
