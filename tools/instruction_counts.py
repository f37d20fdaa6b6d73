#!/usr/bin/env python3
# Instructions per IK cycle, per input case, independent of timer noise: runs cms_insn_count
# (bench/insn_count.cpp) under callgrind (x86-64) and under qemu-user with bench/qemu_insn_plugin.c
# (x86-64 as a cross-check of the plugin, aarch64, armhf), writes one JSON for tools/bench_report.py.
#
# Method. Every cycle is a region of its own: under callgrind (--collect-atstart=no) the program
# switches collection on and off around ik_step and dumps after each cycle, so dump k holds cycle
# k's instructions; under qemu the plugin reads its counter (an inline add on every executed
# instruction) at each entry of cms_insn_mark, which brackets every cycle. The case `empty` runs
# the same regions without the call: its (constant) count is the harness, subtracted. Counts are
# exact and deterministic (fixed seeds): the machine's load does not change them.
import argparse
import json
import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile

CYCLE_RE = re.compile(r"^cycle (\d+) passes (-?\d+) locked 0x([0-9a-f]+) status (\d+) policy (\w+) compensate ([01]) "
                      r"scale (\w+)$")
MEAS_REJECTED = 1 << 1


def run(cmd, **kw):
    return subprocess.run(cmd, check=True, text=True, **kw)


def parse_cycles(stdout):
    out = []
    for line in stdout.splitlines():
        m = CYCLE_RE.match(line)
        if m:
            out.append({"passes": int(m.group(2)), "locked": int(m.group(3), 16), "status": int(m.group(4)),
                        "policy": m.group(5), "compensate": int(m.group(6)), "scale": m.group(7)})
    return out


def list_cases(cmd):
    out = run(cmd + ["--list"], capture_output=True).stdout
    return [(l.split(None, 1)[0], l.split(None, 1)[1].strip()) for l in out.splitlines() if l.strip()]


def callgrind_counts(binary, case, cycles, tmp):
    """Per-cycle instruction counts of one case under callgrind (one dump per cycle)."""
    base = os.path.join(tmp, "cg.out")
    cmd = ["valgrind", "--tool=callgrind", "--collect-atstart=no", "--callgrind-out-file=" + base,
           binary, "--case", case, "--cycles", str(cycles)]
    res = run(cmd, capture_output=True)
    meta = parse_cycles(res.stdout)
    counts = []
    for k in range(1, len(meta) + 1):
        path = "%s.%d" % (base, k)
        with open(path) as f:
            m = re.search(r"^totals: (\d+)", f.read(), re.M)
        counts.append(int(m.group(1)) if m else 0)
        os.unlink(path)
    for name in os.listdir(tmp):
        os.unlink(os.path.join(tmp, name))
    return counts, [0] * len(counts), meta


def qemu_counts(qemu, plugin, binary, case, cycles, tmp):
    """Per-cycle (instructions, divides + square roots) of one case under qemu-user + the plugin."""
    out = os.path.join(tmp, "marks.txt")
    cmd = qemu + ["-plugin", "%s,mark=cms_insn_mark,out=%s,lines=on" % (plugin, out), binary, "--case", case,
                  "--cycles", str(cycles)]
    res = run(cmd, capture_output=True)
    meta = parse_cycles(res.stdout)
    with open(out) as f:
        marks = [tuple(map(int, l.split())) for l in f if not l.startswith("total")]
    os.unlink(out)
    if len(marks) != 2 * len(meta):
        sys.exit("instruction_counts: %s: %d marks for %d cycles (expected two per cycle)" % (case, len(marks), len(meta)))
    insns = [marks[2 * k + 1][0] - marks[2 * k][0] for k in range(len(meta))]
    slow = [marks[2 * k + 1][1] - marks[2 * k][1] for k in range(len(meta))]
    for k, m in enumerate(meta):  # distinct 64-byte lines touched inside the region (harness included)
        m["code_lines"], m["data_lines"] = marks[2 * k + 1][2], marks[2 * k + 1][3]
    return insns, slow, meta


def summary(values):
    s = sorted(values)
    return {"n": len(s), "min": s[0], "median": statistics.median_low(s), "max": s[-1]}


def analyse(per_case, nominal="nominal"):
    """Per-case statistics, counts by eq. (10) pass count, and the extrapolated 6-pass bound."""
    nom = statistics.median_low(per_case[nominal]["insns"])
    cases = {}
    by_passes = {}
    for name, d in per_case.items():
        ins, slow, meta = d["insns"], d["slow"], d["meta"]
        k_max = max(range(len(ins)), key=lambda k: ins[k])
        s = summary(ins)
        s["ratio_max_to_nominal"] = s["max"] / nom
        s["ratio_median_to_nominal"] = s["median"] / nom
        s["slow"] = summary(slow)
        s["passes_max"] = max(m["passes"] for m in meta)
        s["worst"] = {"cycle": k_max, **meta[k_max], "slow": slow[k_max]}
        s["meas_rejected"] = sum(1 for m in meta if m["status"] & MEAS_REJECTED)
        no_pass = [c for c, m in zip(ins, meta) if m["passes"] == 0]
        s["max_0_passes"] = max(no_pass) if no_pass else None
        if "code_lines" in meta[0]:
            s["code_lines_max"] = max(m["code_lines"] for m in meta)
            s["data_lines_max"] = max(m["data_lines"] for m in meta)
        cases[name] = s
        if name == "empty":
            continue
        for c, sl, m in zip(ins, slow, meta):
            if m["status"] & MEAS_REJECTED:
                continue  # the braking path: no eq. (5) at all
            by_passes.setdefault(m["passes"], {"insns": [], "slow": []})
            by_passes[m["passes"]]["insns"].append(c)
            by_passes[m["passes"]]["slow"].append(sl)
    bp = {str(p): {**summary(v["insns"]), "slow_max": max(v["slow"])} for p, v in sorted(by_passes.items())}
    # Cost of one eq. (10) pass: case pass_cost runs every locked input with compensation on and
    # then off; (on - off) / passes is what that cycle's re-solutions (eq. 5's 2x6 and 4x6 SVDs of
    # fixed sweep counts, Fig. 3 again) cost. The bound of test_bounded_work.cpp, at most kJoints
    # = 6 passes, then gives: largest cycle without a pass + 6 x largest cost per pass.
    pc = per_case["pass_cost"]
    per_pass, per_pass_slow = [], []
    for k in range(0, len(pc["insns"]) - 1, 2):
        on, off = pc["meta"][k], pc["meta"][k + 1]
        if on["compensate"] == 1 and off["compensate"] == 0 and on["passes"] >= 1:
            per_pass.append((pc["insns"][k] - pc["insns"][k + 1]) / on["passes"])
            per_pass_slow.append((pc["slow"][k] - pc["slow"][k + 1]) / on["passes"])
    if not per_pass:
        sys.exit("instruction_counts: case pass_cost locked no joint with compensation on: no cost per pass "
                 "(raise --cycles)")
    m0 = bp["0"]["max"]
    s0 = bp["0"]["slow_max"]
    inc = max(per_pass)
    inc_slow = max(per_pass_slow)
    bound = {"max_0_passes": m0, "per_pass_max": inc, "per_pass_median": statistics.median(per_pass),
             "per_pass_pairs": len(per_pass), "passes_bound": 6, "bound": m0 + 6 * inc,
             "slow_max_0_passes": s0, "slow_per_pass_max": inc_slow, "slow_bound": s0 + 6 * inc_slow,
             "observed_max": max(v["max"] for v in bp.values()),
             "code_lines_max": max(c.get("code_lines_max", 0) for c in cases.values()),
             "data_lines_max": max(c.get("data_lines_max", 0) for c in cases.values()),
             "observed_passes_max": max(int(p) for p in bp)}
    return {"nominal_median": nom, "cases": cases, "by_passes": bp, "bound": bound}


def measure(label, counter, cases, cycles, adversarial_cycles):
    per_case = {}
    for name, _ in cases:
        n = adversarial_cycles if name == "adversarial" else cycles
        ins, slow, meta = counter(name, n)
        per_case[name] = {"insns": ins, "slow": slow, "meta": meta}
        print("  %-8s %-22s %6d cycles: median %7d, max %7d instructions" %
              (label, name, n, statistics.median_low(ins), max(ins)), flush=True)
    harness = per_case.pop("empty")
    h = statistics.median_low(harness["insns"])
    if min(harness["insns"]) != max(harness["insns"]):
        print("  %s: harness count not constant: %s" % (label, summary(harness["insns"])))
    for d in per_case.values():
        d["insns"] = [c - h for c in d["insns"]]
        d["slow"] = [s - statistics.median_low(harness["slow"]) for s in d["slow"]]
    res = analyse(per_case)
    res["harness"] = h
    if "code_lines" in harness["meta"][0]:
        res["harness_lines"] = [max(m["code_lines"] for m in harness["meta"]),
                                max(m["data_lines"] for m in harness["meta"])]
    return res, per_case


def code_footprint(nm, binary):
    """Bytes of code of every cms::core function in the binary (mangled _ZN3cms4core...): an upper
    bound of the IK cycle's own code (libm's comes on top), from nm -S."""
    try:
        out = run([nm, "-S", "--defined-only", binary], capture_output=True).stdout
    except (OSError, subprocess.CalledProcessError):
        return None
    total = 0
    for line in out.splitlines():
        parts = line.split(None, 3)
        if len(parts) == 4 and parts[2] in "tTwW" and parts[3].startswith("_ZN3cms4core"):
            total += int(parts[1], 16)
    return total


def compiler_of(binary):
    """The compiler that built the binary, from its .comment section."""
    try:
        out = run(["readelf", "-p", ".comment", binary], capture_output=True).stdout
    except (OSError, subprocess.CalledProcessError):
        return "?"
    m = re.search(r"(GCC: .*|clang version .*)", out)
    return m.group(1).strip() if m else "?"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--x86", required=True, help="host cms_insn_count")
    ap.add_argument("--aarch64", help="cms_insn_count cross-built for aarch64")
    ap.add_argument("--armhf", help="cms_insn_count cross-built for armhf")
    ap.add_argument("--plugin", required=True, help="libcms_insn.so (bench/qemu_insn_plugin.c, host build)")
    ap.add_argument("--cycles", type=int, default=1000)
    ap.add_argument("--adversarial-cycles", type=int, default=10000)
    ap.add_argument("--json", required=True)
    a = ap.parse_args()

    cases = list_cases([a.x86])
    tmp = tempfile.mkdtemp(prefix="cms-insn-")
    result = {"cycles": a.cycles, "adversarial_cycles": a.adversarial_cycles,
              "case_descriptions": dict(cases), "arches": {}}
    try:
        vg = run(["valgrind", "--version"], capture_output=True).stdout.strip()
        qv = run(["qemu-x86_64", "--version"], capture_output=True).stdout.splitlines()[0]
        print("== instruction counts: x86-64 under %s" % vg, flush=True)
        x86, x86_raw = measure("x86-64", lambda c, n: callgrind_counts(a.x86, c, n, tmp), cases, a.cycles,
                               a.adversarial_cycles)
        x86["tool"] = vg + " --tool=callgrind"
        x86["footprint_bytes"] = code_footprint("nm", a.x86)
        x86["compiler"] = compiler_of(a.x86)
        result["arches"]["x86_64"] = x86

        # The plugin on the same x86-64 binary: the per-cycle counts must equal callgrind's (the
        # two tools share nothing), which is what the ARM figures below rest on.
        print("== cross-check: the qemu plugin on the x86-64 binary (%s)" % qv, flush=True)
        q86, q86_raw = measure("qemu-x86", lambda c, n: qemu_counts(["qemu-x86_64"], a.plugin, a.x86, c, n, tmp),
                               cases, a.cycles, a.adversarial_cycles)
        diffs = [q - c for name in x86_raw for q, c in zip(q86_raw[name]["insns"], x86_raw[name]["insns"])]
        result["crosscheck_x86"] = {"tool": qv, "cycles": len(diffs), "max_abs_difference": max(abs(d) for d in diffs),
                                    "harness_qemu": q86["harness"], "harness_callgrind": x86["harness"]}
        x86["slow"] = {name: summary(q86_raw[name]["slow"]) for name in q86_raw}  # callgrind has no split
        x86["harness_lines"] = q86["harness_lines"]
        for name, c in q86["cases"].items():
            x86["cases"][name]["code_lines_max"] = c["code_lines_max"]
            x86["cases"][name]["data_lines_max"] = c["data_lines_max"]
        for key in ("slow_max_0_passes", "slow_per_pass_max", "slow_bound", "code_lines_max", "data_lines_max"):
            x86["bound"][key] = q86["bound"][key]
        print("  per-cycle difference qemu plugin - callgrind: max |d| = %d over %d cycles" %
              (result["crosscheck_x86"]["max_abs_difference"], len(diffs)))
        if result["crosscheck_x86"]["max_abs_difference"] != 0:
            # The two tools disagree on the same binary: the plugin (or the region marking) is
            # broken, and the ARM counts would be unfounded.
            sys.exit("instruction_counts: qemu plugin and callgrind disagree on x86-64 (max |d| = %d)"
                     % result["crosscheck_x86"]["max_abs_difference"])

        # As toolchains/cross-common.cmake's emulator: the cross libraries with the cross loader.
        for arch, binary, qemu, nm in (("aarch64", a.aarch64, ["qemu-aarch64", "-L", "/usr/aarch64-linux-gnu",
                                                               "-E", "LD_LIBRARY_PATH=/usr/aarch64-linux-gnu/lib"],
                                        "aarch64-linux-gnu-nm"),
                                       ("armhf", a.armhf, ["qemu-arm", "-L", "/usr/arm-linux-gnueabihf",
                                                           "-E", "LD_LIBRARY_PATH=/usr/arm-linux-gnueabihf/lib"],
                                        "arm-linux-gnueabihf-nm")):
            if not binary:
                continue
            print("== instruction counts: %s under %s + bench/qemu_insn_plugin.c" % (arch, qemu[0]), flush=True)
            res, _ = measure(arch, lambda c, n, b=binary, q=qemu: qemu_counts(q, a.plugin, b, c, n, tmp), cases,
                             a.cycles, a.adversarial_cycles)
            res["tool"] = run([qemu[0], "--version"], capture_output=True).stdout.splitlines()[0] + \
                " -plugin libcms_insn.so (bench/qemu_insn_plugin.c)"
            res["footprint_bytes"] = code_footprint(nm, binary)
            res["compiler"] = compiler_of(binary)
            result["arches"][arch] = res
    finally:
        shutil.rmtree(tmp, ignore_errors=True)

    with open(a.json, "w") as f:
        json.dump(result, f, indent=1)
    for arch, res in result["arches"].items():
        worst = max(res["cases"].items(), key=lambda kv: kv[1]["max"])
        print("%s: nominal median %d instructions; worst %d (%s, %d eq. (10) passes) = %.2fx; "
              "6-pass bound %d = %.2fx" % (arch, res["nominal_median"], worst[1]["max"], worst[0],
                                           worst[1]["worst"]["passes"], worst[1]["ratio_max_to_nominal"],
                                           res["bound"]["bound"], res["bound"]["bound"] / res["nominal_median"]))


if __name__ == "__main__":
    main()
