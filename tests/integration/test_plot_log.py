#!/usr/bin/python3
# Test of tools/plot_log.py: a short cms-ik simulate run turned into the Fig. 5-7
# PNGs, with and without the optional inputs, and a bad log refused with exit 2.
import argparse
import os
import shutil
import subprocess
import sys

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def run(cmd, **kw):
    return subprocess.run(cmd, capture_output=True, text=True, **kw)


def check_pngs(out, prefix):
    problems = []
    for n in (5, 6, 7):
        path = os.path.join(out, f"{prefix}-fig{n}.png")
        if not os.path.isfile(path):
            problems.append(f"{path}: missing")
            continue
        with open(path, "rb") as f:
            head = f.read(8)
        size = os.path.getsize(path)
        if head != PNG_SIGNATURE:
            problems.append(f"{path}: no PNG signature")
        if size < 10000:  # an empty 3-panel figure is still bigger than this
            problems.append(f"{path}: only {size} bytes")
    return problems


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--cms-ik", required=True)
    p.add_argument("--script", required=True)
    p.add_argument("--work", required=True)
    a = p.parse_args()
    shutil.rmtree(a.work, ignore_errors=True)
    os.makedirs(a.work)
    log, summary, cfg = (os.path.join(a.work, n) for n in ("log.csv", "summary.json", "config.json"))
    sim = run([a.cms_ik, "simulate", "--duration", "2", "--log", log, "--summary", summary, "--quiet"])
    if sim.returncode != 0:
        sys.exit(f"cms-ik simulate failed ({sim.returncode}): {sim.stderr}")
    dump = run([a.cms_ik, "config", "--dump"])
    if dump.returncode != 0:
        sys.exit(f"cms-ik config --dump failed: {dump.stderr}")
    with open(cfg, "w", encoding="utf-8") as f:
        f.write(dump.stdout)

    problems = []
    out = os.path.join(a.work, "png")
    cases = [
        ("full", ["--summary", summary, "--limits-from-config", cfg, "--uncompensated", log]),
        ("bare", []),
    ]
    for prefix, extra in cases:
        r = run([sys.executable, a.script, log, "--out", out, "--prefix", prefix] + extra)
        if r.returncode != 0:
            problems.append(f"plot_log.py ({prefix}) exit {r.returncode}: {r.stderr.strip()}")
            continue
        problems += check_pngs(out, prefix)
    # Default prefix: the log's name.
    r = run([sys.executable, a.script, log, "--out", out])
    problems += [f"default prefix: {r.stderr.strip()}"] if r.returncode != 0 else check_pngs(out, "log")

    bad = os.path.join(a.work, "bad.csv")
    with open(bad, "w", encoding="utf-8") as f:
        f.write("t_s,q1_rad\n0,0\n")
    r = run([sys.executable, a.script, bad, "--out", out])
    if r.returncode != 2 or "missing" not in r.stderr or r.stderr.count("\n") != 1:
        problems.append(f"bad log: exit {r.returncode}, stderr {r.stderr!r}, expected 2 and one line naming the columns")

    for line in problems:
        print("FAIL:", line)
    if problems:
        return 1
    print("plot_log.py: all PNGs written and valid")
    return 0


if __name__ == "__main__":
    sys.exit(main())
