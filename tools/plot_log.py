#!/usr/bin/python3
# Turns a cms-ik run log (docs/log-format.md) into the PNGs of the paper's
# Figs. 5-7: task velocities, joint velocity/acceleration saturation and sigmas, q(t).
"""Plot a cms-ik run log as the paper's Figs. 5, 6 and 7.

  plot_log.py LOG.csv --out DIR [--prefix NAME] [--summary SUMMARY.json]
              [--limits-from-config CONFIG.json] [--uncompensated LOG2.csv]

Writes DIR/NAME-fig5.png (task velocities xi_dot and eta_dot, desired dashed,
lock onsets as vertical dashed lines), NAME-fig6.png (|u|/qd_max and
|du/Ts|/qdd_max per joint with the Fig. 3 scaling cycles shaded; sigma_P,
sigma_S, sigma_T with epsilon) and NAME-fig7.png (q(t) in degrees with the
joint limits; with --uncompensated, also that run's xi_dot as in Fig. 7b).

Velocities are forward differences of the logged r and r_d: (r_{k+1} - r_k)/Ts
at t_k, i.e. the motion the command u_k produced over [t_k, t_k+1).
Limits and epsilon come from --limits-from-config (the output of
`cms-ik config --dump`, or any file `cms-ik --config` accepts, when it holds the
robot and ik keys), else from the built-in paper values below.
Exit codes: 0 written; 2 bad arguments or input (one line on stderr).
"""

import argparse
import json
import math
import os
import sys

try:
    import matplotlib

    matplotlib.use("Agg")  # files only: no display needed (CI, ssh)
    import matplotlib.pyplot as plt
    import numpy as np
except ImportError as e:  # pragma: no cover - depends on the machine
    sys.exit(f"plot_log.py: {e}; install python3-matplotlib (tools/setup-deps.sh)")

# The paper's limits and epsilon (docs/robot-model.md, "Limits";
# the same numbers as core/src/robot_model.cpp). Used only when no
# --limits-from-config is given; deg, deg/s, deg/s^2 here, converted below.
PAPER_Q_MIN_DEG = [-130, -128, -30, -180, -58, -180]
PAPER_Q_MAX_DEG = [130, -42, 78, 180, 58, 180]
PAPER_QD_MAX_DEG_S = [69, 57, 69, 76, 76, 120]
PAPER_QDD_MAX_DEG_S2 = [98, 70, 128, 33, 95, 77]
PAPER_EPSILON = 0.2

JOINTS = 6
TASK = ["R_m", "alpha_rad", "z_m", "roll_rad", "pitch_rad", "yaw_rad"]
REQUIRED = (["t_s"] + [f"q{i}_rad" for i in range(1, 7)] + [f"u{i}_rad_s" for i in range(1, 7)]
            + ["rd_" + n for n in TASK] + ["r_" + n for n in TASK]
            + ["sigma_P", "sigma_S", "sigma_T", "scale_case", "locked_mask"])
JOINT_COLOURS = ["tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown"]


class InputError(Exception):
    pass


class Limits:
    def __init__(self, q_min, q_max, qd_max, qdd_max, epsilon, source):
        self.q_min, self.q_max = np.asarray(q_min), np.asarray(q_max)
        self.qd_max, self.qdd_max = np.asarray(qd_max), np.asarray(qdd_max)
        self.epsilon, self.source = epsilon, source


def paper_limits():
    r = [math.radians(x) for x in PAPER_Q_MIN_DEG], [math.radians(x) for x in PAPER_Q_MAX_DEG]
    v = [math.radians(x) for x in PAPER_QD_MAX_DEG_S], [math.radians(x) for x in PAPER_QDD_MAX_DEG_S2]
    return Limits(r[0], r[1], v[0], v[1], PAPER_EPSILON, "paper defaults")


def config_limits(path):
    """Limits from a cms-ik configuration; keys it leaves out keep the paper's values."""
    try:
        with open(path, encoding="utf-8") as f:
            cfg = json.load(f)
    except (OSError, ValueError) as e:
        raise InputError(f"{path}: cannot read the configuration ({e}), expected the output of cms-ik config --dump")
    base = paper_limits()
    robot, ik = cfg.get("robot", {}), cfg.get("ik", {})

    def joints(key, default):
        v = robot.get(key)
        if v is None:
            return default
        if not (isinstance(v, list) and len(v) == JOINTS and all(isinstance(x, (int, float)) for x in v)):
            raise InputError(f"{path}: key 'robot.{key}' must be an array of 6 numbers")
        return np.asarray(v, dtype=float)

    return Limits(joints("q_min_rad", base.q_min), joints("q_max_rad", base.q_max),
                  joints("qd_max_rad_s", base.qd_max), joints("qdd_max_rad_s2", base.qdd_max),
                  float(ik.get("epsilon", base.epsilon)), os.path.basename(path))


def read_log(path):
    try:
        with open(path, encoding="utf-8") as f:
            header = f.readline().strip().split(",")
            data = np.loadtxt(f, delimiter=",", ndmin=2)
    except OSError as e:
        raise InputError(f"{path}: cannot read the log ({e.strerror})")
    except ValueError as e:
        raise InputError(f"{path}: not a numeric CSV after the header ({e})")
    missing = [c for c in REQUIRED if c not in header]
    if missing:
        raise InputError(f"{path}: column(s) {', '.join(missing)} missing, expected a cms-ik log (log-format.md)")
    if data.shape[0] < 3:
        raise InputError(f"{path}: {data.shape[0]} rows, expected at least 3 cycles to differentiate")
    if data.shape[1] != len(header):
        raise InputError(f"{path}: {data.shape[1]} fields per row but {len(header)} header columns")
    return {name: data[:, i] for i, name in enumerate(header)}


def lock_onsets(log, summary):
    """[(t, joint)] of every lock onset: the summary's lock_events if given, else locked_mask 0->1 edges."""
    if summary is not None and isinstance(summary.get("lock_events"), list):
        return [(float(e["onset_s"]), int(e["joint"])) for e in summary["lock_events"]]
    mask = log["locked_mask"].astype(np.int64)
    out = []
    for j in range(JOINTS):
        bit = (mask >> j) & 1
        for k in np.flatnonzero((bit[1:] == 1) & (bit[:-1] == 0)) + 1:
            out.append((float(log["t_s"][k]), j + 1))
        if bit[0] == 1:
            out.append((float(log["t_s"][0]), j + 1))
    return sorted(out)


def mark_locks(ax, onsets, label=True):
    for i, (t, j) in enumerate(onsets):
        ax.axvline(t, color="k", linestyle="--", linewidth=0.9, alpha=0.7,
                   label=(f"lock onset (A{j}, t = {t:.2f} s)" if label and i < 3 else None))


def rates(log, prefix, Ts):
    """Forward differences of the task columns: xi_dot = [R_dot, R*alpha_dot, z_dot], eta_dot; at t[:-1]."""
    col = {n: log[prefix + n] for n in TASK}
    d = {n: np.diff(np.unwrap(col[n]) if n.endswith("_rad") else col[n]) / Ts for n in TASK}
    tangential = col["R_m"][:-1] * d["alpha_rad"]
    return [d["R_m"], tangential, d["z_m"]], [d["roll_rad"], d["pitch_rad"], d["yaw_rad"]]


def plot_xi(ax, t, log, Ts, onsets, title):
    xi, _ = rates(log, "r_", Ts)
    xi_d, _ = rates(log, "rd_", Ts)
    names = [r"$\dot R$", r"$R\,\dot\alpha$", r"$\dot z$"]
    for v, vd, n, c in zip(xi, xi_d, names, ["tab:blue", "tab:green", "tab:red"]):
        ax.plot(t, v, color=c, linewidth=1.3, label=n)
        ax.plot(t, vd, color=c, linewidth=1.0, linestyle="--", alpha=0.8)
    ax.plot([], [], color="grey", linestyle="--", label="desired")
    mark_locks(ax, onsets)
    ax.set_title(title)
    ax.set_xlabel("t [s]")
    ax.set_ylabel(r"$\dot\xi$ [m/s]")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)


def fig5(log, Ts, onsets, path):
    t = log["t_s"][:-1]
    _, eta = rates(log, "r_", Ts)
    _, eta_d = rates(log, "rd_", Ts)
    fig, (a, b) = plt.subplots(1, 2, figsize=(12, 4.2), constrained_layout=True)
    plot_xi(a, t, log, Ts, onsets, r"(a) task velocities $\dot\xi$ (secondary task B)")
    for v, vd, n, c in zip(eta, eta_d, [r"$\dot\rho$ (roll)", r"$\dot\theta$ (pitch)", r"$\dot\psi$ (yaw)"],
                           ["tab:purple", "tab:orange", "tab:brown"]):
        b.plot(t, v, color=c, linewidth=1.3, label=n)
        b.plot(t, vd, color=c, linewidth=1.0, linestyle="--", alpha=0.8)
    b.plot([], [], color="grey", linestyle="--", label="desired")
    mark_locks(b, onsets)
    b.set_title(r"(b) task velocities $\dot\eta$ (roll, pitch: primary task A)")
    b.set_xlabel("t [s]")
    b.set_ylabel(r"$\dot\eta$ [rad/s]")
    b.grid(True, alpha=0.3)
    b.legend(loc="best", fontsize=8)
    fig.suptitle("Fig. 5: task velocities (forward differences of the log), desired dashed")
    fig.savefig(path, dpi=110)
    plt.close(fig)


def shade_scaling(ax, t, case):
    """Shade the cycles where Fig. 3 scaled the command: case 1 uniform, case 2 increment."""
    for value, colour, label in [(1, "gold", "uniform scaling (case 1)"), (2, "tomato", "increment scaling (case 2)")]:
        on = case == value
        if not on.any():
            continue
        edges = np.flatnonzero(np.diff(np.concatenate(([0], on.astype(np.int8), [0]))))
        dt = t[1] - t[0]
        for i, (s, e) in enumerate(zip(edges[::2], edges[1::2])):
            ax.axvspan(t[s], t[e - 1] + dt, color=colour, alpha=0.35, linewidth=0, label=label if i == 0 else None)


def fig6(log, Ts, limits, onsets, path):
    t = log["t_s"]
    u = np.stack([log[f"u{i}_rad_s"] for i in range(1, 7)], axis=1)
    du = np.diff(np.vstack([np.zeros((1, JOINTS)), u]), axis=0)  # u_{-1} = 0: at rest before the start
    vel = np.abs(u) / limits.qd_max
    acc = np.abs(du) / (Ts * limits.qdd_max)
    case = log["scale_case"].astype(int)
    fig, (a, b, c) = plt.subplots(3, 1, figsize=(11, 9), sharex=True, constrained_layout=True)
    for ax, v, what in [(a, vel, r"$|u_i| / \dot q_{i,max}$"), (b, acc, r"$|\Delta u_i / T_s| / \ddot q_{i,max}$")]:
        shade_scaling(ax, t, case)
        for j in range(JOINTS):
            ax.plot(t, v[:, j], color=JOINT_COLOURS[j], linewidth=1.1, label=f"A{j + 1}")
        ax.axhline(1.0, color="k", linewidth=0.9, linestyle="-.", label="limit")
        ax.set_ylabel(what)
        mark_locks(ax, onsets, label=False)
        # Head room above the limit line keeps the legend off the curves.
        ax.set_ylim(0, max(1.45, float(np.nanmax(v)) * 1.1))
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize=7, ncol=5)
    a.set_title("(a) joint velocity (top) and acceleration (middle) relative to their limits; "
                "shaded: Fig. 3 scaling active")
    for name, colour, label in [("sigma_P", "tab:blue", r"$\sigma_P$ ($J_A$)"),
                                ("sigma_S", "tab:red", r"$\sigma_S$ ($J_B(I - J_A^\circ J_A)$)"),
                                ("sigma_T", "tab:green", r"$\sigma_T$ ($J$)")]:
        c.plot(t, log[name], color=colour, linewidth=1.3, label=label)
    c.axhline(limits.epsilon, color="k", linestyle="--", linewidth=1.0, label=rf"$\epsilon$ = {limits.epsilon:g}")
    mark_locks(c, onsets)
    c.set_title("(b) smallest singular values")
    c.set_xlabel("t [s]")
    c.set_ylabel(r"$\sigma$")
    c.set_ylim(bottom=0)
    c.grid(True, alpha=0.3)
    c.legend(loc="best", fontsize=8)
    fig.suptitle(f"Fig. 6: saturation and singular values (limits: {limits.source})")
    fig.savefig(path, dpi=110)
    plt.close(fig)


def fig7(log, Ts, limits, onsets, path, uncompensated):
    t = log["t_s"]
    panels = 2 if uncompensated is not None else 1
    fig, axes = plt.subplots(1, panels, figsize=(6.5 * panels, 4.6), constrained_layout=True, squeeze=False)
    a = axes[0][0]
    for j in range(JOINTS):
        colour = JOINT_COLOURS[j]
        a.plot(t, np.degrees(log[f"q{j + 1}_rad"]), color=colour, linewidth=1.3, label=f"A{j + 1}")
        # A limit far outside the motion would squash the plot: show the ones within reach.
        q = np.degrees(log[f"q{j + 1}_rad"])
        span = max(20.0, float(q.max() - q.min()))
        for lim in (math.degrees(limits.q_min[j]), math.degrees(limits.q_max[j])):
            if q.min() - span <= lim <= q.max() + span:
                a.axhline(lim, color=colour, linestyle=":", linewidth=1.1)
    a.plot([], [], color="grey", linestyle=":", label="joint limits")
    mark_locks(a, onsets)
    a.set_title("(a) joint positions q(t)")
    a.set_xlabel("t [s]")
    a.set_ylabel("q [deg]")
    a.grid(True, alpha=0.3)
    a.legend(loc="best", fontsize=8, ncol=2)
    if uncompensated is not None:
        ulog, uonsets = uncompensated
        plot_xi(axes[0][1], ulog["t_s"][:-1], ulog, Ts, uonsets,
                r"(b) $\dot\xi$ without compensation of $\dot r_L$ (eq. 10 off)")
    fig.suptitle("Fig. 7: joint motion" + (" and the uncompensated run" if panels == 2 else ""))
    fig.savefig(path, dpi=110)
    plt.close(fig)


def period(log, summary):
    if summary is not None and isinstance(summary.get("Ts_s"), (int, float)):
        return float(summary["Ts_s"])
    return float(log["t_s"][1] - log["t_s"][0])


def read_summary(path):
    if path is None:
        return None
    try:
        with open(path, encoding="utf-8") as f:
            return json.load(f)
    except (OSError, ValueError) as e:
        raise InputError(f"{path}: cannot read the run summary ({e})")


def main(argv):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("log", help="per-cycle log written by cms-ik (CSV)")
    p.add_argument("--out", required=True, help="directory for the PNGs (created if missing)")
    p.add_argument("--prefix", help="file name prefix (default: the log's name without .csv)")
    p.add_argument("--summary", help="the run's summary JSON: Ts and the lock events come from it")
    p.add_argument("--limits-from-config", metavar="CONFIG.json",
                   help="joint limits and epsilon from `cms-ik config --dump` output (default: the paper's)")
    p.add_argument("--uncompensated", metavar="LOG2.csv",
                   help="log of the same run with --no-compensation: adds Fig. 7(b)")
    a = p.parse_args(argv)
    try:
        log = read_log(a.log)
        summary = read_summary(a.summary)
        limits = config_limits(a.limits_from_config) if a.limits_from_config else paper_limits()
        Ts = period(log, summary)
        if not Ts > 0:
            raise InputError(f"{a.log}: t_s does not increase, expected one row per cycle")
        onsets = lock_onsets(log, summary)
        unc = None
        if a.uncompensated:
            ulog = read_log(a.uncompensated)
            unc = (ulog, lock_onsets(ulog, None))
        os.makedirs(a.out, exist_ok=True)
        prefix = a.prefix or os.path.splitext(os.path.basename(a.log))[0]
        paths = [os.path.join(a.out, f"{prefix}-fig{n}.png") for n in (5, 6, 7)]
        fig5(log, Ts, onsets, paths[0])
        fig6(log, Ts, limits, onsets, paths[1])
        fig7(log, Ts, limits, onsets, paths[2], unc)
    except InputError as e:
        print(f"plot_log.py: {e}", file=sys.stderr)
        return 2
    for path in paths:
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
