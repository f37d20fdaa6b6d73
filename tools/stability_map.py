#!/usr/bin/env python3
"""The stability map of docs/IK.md: paper-sec5 offline (cms-ik simulate) for CLIK gains K x plant
delays, with the Smith predictor (model = plant) and without it (the IK on the measured q).

Per run: the worst steady |u| (max over the joints of |u| for t >= 15 s, while following, in
deg/s) and whether it settled (that figure < 1 deg/s, Section V's window). Prints a Markdown
table.

usage: tools/stability_map.py [--cms-ik build/release/firmware/cms-ik]
"""
import argparse
import csv
import json
import math
import os
import subprocess
import sys
import tempfile

GAINS = [2, 5, 10, 20, 40]
DELAYS = [0.0, 0.024, 0.04, 0.06, 0.1]
STEADY_FROM_S = 15.0
SETTLED_DEG_S = 1.0


def worst_steady_u(cms_ik, tmp, gain, delay, predictor):
    cfg = json.loads(subprocess.run([cms_ik, "config", "--dump"], check=True, capture_output=True, text=True).stdout)
    cfg["ik"]["K_per_s"] = [gain] * 6
    cfg_path = os.path.join(tmp, "cfg.json")
    with open(cfg_path, "w") as f:
        json.dump(cfg, f)
    log = os.path.join(tmp, "log.csv")
    cmd = [cms_ik, "simulate", "--scenario", "paper-sec5", "--config", cfg_path, "--delay", str(delay),
           "--predictor-delay", str(delay if predictor else 0.0), "--log", log,
           "--summary", os.path.join(tmp, "summary.json"), "--quiet"]
    subprocess.run(cmd, check=True)
    worst = 0.0
    with open(log) as f:
        for row in csv.DictReader(f):
            if float(row["t_s"]) >= STEADY_FROM_S:
                worst = max(worst, max(abs(float(row[f"u{j}_rad_s"])) for j in range(1, 7)))
    return math.degrees(worst)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--cms-ik", default="build/release/firmware/cms-ik")
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        print("| K (1/s) | " + " | ".join(f"d = {d:g} s" for d in DELAYS) + " |")
        print("|---|" + "---|" * len(DELAYS))
        for gain in GAINS:
            cells = []
            for d in DELAYS:
                with_p = worst_steady_u(a.cms_ik, tmp, gain, d, True)
                without = worst_steady_u(a.cms_ik, tmp, gain, d, False)
                mark = lambda u: f"{u:.2f}" + ("" if u < SETTLED_DEG_S else " **osc**")
                cells.append(f"{mark(with_p)} / {mark(without)}")
            print(f"| {gain} | " + " | ".join(cells) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
