#!/usr/bin/env python3
# Streams a reference trajectory to cms-ik over UDP as CMSR v1 datagrams (reference-stream.md),
# from a recorded CSV or the built-in paper-sec5 ramp, with optional faults for demos and tests.
"""Send a desired cabin trajectory r_d to `cms-ik run --udp [ADDR:]PORT`.

One 120-byte CMSR v1 datagram per sample, at --rate (default 1/Ts = 1/12 ms),
with the velocity fields filled in (unless --no-velocity). The trajectory is
either the built-in paper-sec5 ramp (r(q0) + t * 0.25 m/s along R) or a
recorded CSV (t_s,R_m,alpha_rad,z_m,roll_rad,pitch_rad,yaw_rad[,dR_m_s,...]),
sampled at the send times by linear interpolation like `cms-ik simulate`.
The sender exits when the trajectory ends (or at --stop-after), after which
the receiver times out: that is the normal end of a streamed run.
"""

import argparse
import csv
import random
import socket
import struct
import sys
import time
import zlib

MAGIC = b"CMSR"
VERSION = 1
FLAG_VELOCITY = 0x0001
# Everything but the CRC; the CRC (u32) follows at offset 116.
BODY = struct.Struct("<4sHHIQ6d6d")
assert BODY.size == 116
DATAGRAM_SIZE = 120
TS_S = 0.012  # the controller's cycle (robot-model.md)

# r(q0) for q0 = [0, -90, 70, 0, 20, 0] deg: the core's task_value() printed with %.17g
# (cms::core::task_value(paper_default().robot, paper_q0())); tests check it against the core.
PAPER_R0 = (1.7299960441884676, 0.0, 3.7299875527655852, 0.0, -1.1102230246251565e-16, 0.0)
SEC5_SPEED_M_S = 0.25
SEC5_DURATION_S = 20.0

CSV_POS = ["R_m", "alpha_rad", "z_m", "roll_rad", "pitch_rad", "yaw_rad"]
CSV_VEL = ["dR_m_s", "dalpha_rad_s", "dz_m_s", "droll_rad_s", "dpitch_rad_s", "dyaw_rad_s"]


def encode(seq, t_ns, r, rd, flags=FLAG_VELOCITY):
    body = BODY.pack(MAGIC, VERSION, flags, seq & 0xFFFFFFFF, t_ns & 0xFFFFFFFFFFFFFFFF, *r, *rd)
    return body + struct.pack("<I", zlib.crc32(body) & 0xFFFFFFFF)


class Ramp:
    """paper-sec5: r0 + t v with v = 0.25 m/s along R (scenarios.cpp)."""

    def __init__(self, r0):
        self.r0 = tuple(r0)
        self.duration_s = SEC5_DURATION_S

    def sample(self, t):
        v = (SEC5_SPEED_M_S, 0.0, 0.0, 0.0, 0.0, 0.0)
        return tuple(a + t * b for a, b in zip(self.r0, v)), v


class CsvTrajectory:
    """A recorded trajectory, interpolated linearly; the last row holds with rate 0."""

    def __init__(self, path):
        with open(path, newline="") as f:
            rows = list(csv.reader(f))
        if not rows:
            raise ValueError(f"{path}: empty file, expected a header row")
        header = [h.strip() for h in rows[0]]
        if header not in (["t_s"] + CSV_POS, ["t_s"] + CSV_POS + CSV_VEL):
            raise ValueError(f"{path}:1: header must be t_s,{','.join(CSV_POS)}[,{','.join(CSV_VEL)}]")
        self.has_vel = len(header) == 13
        self.t, self.x = [], []
        for line, row in enumerate(rows[1:], start=2):
            if not row:
                continue
            if len(row) != len(header):
                raise ValueError(f"{path}:{line}: {len(row)} fields, expected {len(header)}")
            vals = []
            for col, text in enumerate(row, start=1):
                try:
                    v = float(text)
                except ValueError:
                    raise ValueError(f"{path}:{line}:{col}: '{text}' is not a number") from None
                if v != v or v in (float("inf"), float("-inf")):
                    raise ValueError(f"{path}:{line}:{col}: '{text}' is not finite")
                vals.append(v)
            if self.t and not vals[0] > self.t[-1]:
                raise ValueError(f"{path}:{line}:1: t_s must be strictly increasing")
            self.t.append(vals[0])
            self.x.append(vals[1:])
        if not self.t:
            raise ValueError(f"{path}: no data rows")
        self.duration_s = self.t[-1]

    def sample(self, t):
        # Same rules as cms-ik simulate's CsvTrajectory::sample (reference_csv.cpp).
        if t < self.t[0]:
            return tuple(self.x[0][:6]), (0.0,) * 6
        if t >= self.t[-1]:
            last = self.x[-1]
            return tuple(last[:6]), tuple(last[6:]) if (self.has_vel and t == self.t[-1]) else (0.0,) * 6
        lo, hi = 0, len(self.t) - 1
        while hi - lo > 1:
            mid = (lo + hi) // 2
            if self.t[mid] <= t:
                lo = mid
            else:
                hi = mid
        t0, t1 = self.t[lo], self.t[hi]
        a, b = self.x[lo], self.x[hi]
        w = (t - t0) / (t1 - t0)
        r = tuple(a[i] + w * (b[i] - a[i]) for i in range(6))
        if self.has_vel:
            rd = tuple(a[6 + i] + w * (b[6 + i] - a[6 + i]) for i in range(6))
        else:
            rd = tuple((b[i] - a[i]) / (t1 - t0) for i in range(6))
        return r, rd


def positive_int(text):
    n = int(text)
    if n < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {text}")
    return n


def positive_float(text):
    x = float(text)
    if not x > 0.0 or x == float("inf"):
        raise argparse.ArgumentTypeError(f"expected a finite number > 0, got {text}")
    return x


def six_floats(text):
    parts = text.split(",")
    if len(parts) != 6:
        raise argparse.ArgumentTypeError("expected 6 comma-separated numbers R,alpha,z,roll,pitch,yaw")
    return tuple(float(p) for p in parts)


def parse_args(argv):
    p = argparse.ArgumentParser(
        prog="send_reference.py",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="Fault modes (N = every Nth datagram, counted from 1; they combine):\n"
        "  --corrupt-crc N   the Nth, 2Nth, ... datagram is sent with a wrong CRC (its sample is lost)\n"
        "  --garbage N       after every Nth datagram, one extra datagram of random bytes and length\n"
        "  --replay-old N    after every Nth datagram, a resend of the one 10 sequence numbers back\n"
        "  --stop-after S    go silent S seconds in (exit, or resume with --resume-after)\n"
        "  --jump-m D        add D metres to R from --jump-at on (a discontinuous, untrusted stream)\n"
        "Example: cms-ik run --drive sim --udp 127.0.0.1:5005 &  tools/send_reference.py --port 5005",
    )
    p.add_argument("--host", default="127.0.0.1", help="receiver address (default 127.0.0.1)")
    p.add_argument("--port", type=int, default=5005, help="receiver UDP port (default 5005)")
    src = p.add_mutually_exclusive_group()
    src.add_argument("--scenario", choices=["paper-sec5"], default="paper-sec5",
                     help="built-in trajectory (default paper-sec5: r(q0) + t*0.25 m/s along R)")
    src.add_argument("--csv", metavar="FILE", help="recorded trajectory (reference-stream.md 'Recorded trajectory')")
    p.add_argument("--r0", type=six_floats, default=PAPER_R0, metavar="R,ALPHA,Z,ROLL,PITCH,YAW",
                   help="start of the paper-sec5 ramp (default r(q0) of the paper's start pose)")
    p.add_argument("--duration", type=positive_float, metavar="S",
                   help="seconds of trajectory to send (default: paper-sec5 20 s, CSV its last t_s)")
    p.add_argument("--rate", type=positive_float, default=1.0 / TS_S, metavar="HZ",
                   help=f"datagrams per second (default {1.0 / TS_S:.4g} = 1/12 ms)")
    p.add_argument("--start-seq", type=int, default=0, metavar="SEQ",
                   help="first sequence number, 0..4294967295 (e.g. 4294967000 to cross the wrap)")
    p.add_argument("--no-velocity", action="store_true",
                   help="clear flag bit 0: the receiver differentiates r_d itself")
    p.add_argument("--corrupt-crc", type=positive_int, metavar="N", help="send every Nth datagram with a bad CRC")
    p.add_argument("--garbage", type=positive_int, metavar="N", help="send random junk after every Nth datagram")
    p.add_argument("--replay-old", type=positive_int, metavar="N",
                   help="resend an old datagram (10 back) after every Nth datagram")
    p.add_argument("--stop-after", type=positive_float, metavar="S", help="stop sending S seconds in")
    p.add_argument("--resume-after", type=positive_float, metavar="G",
                   help="with --stop-after: resume after G seconds of silence (trajectory time runs on)")
    p.add_argument("--jump-m", type=float, default=0.0, metavar="D", help="step of D metres on R (see --jump-at)")
    p.add_argument("--jump-at", type=float, metavar="S", help="time of the --jump-m step (default: half the duration)")
    p.add_argument("--seed", type=int, default=1, help="random seed of --garbage (default 1)")
    p.add_argument("--quiet", action="store_true", help="no summary line on stderr at the end")
    a = p.parse_args(argv)
    if not 0 < a.port < 65536:
        p.error(f"--port {a.port}: expected 1..65535")
    if not 0 <= a.start_seq <= 0xFFFFFFFF:
        p.error(f"--start-seq {a.start_seq}: expected 0..4294967295")
    if a.resume_after is not None and a.stop_after is None:
        p.error("--resume-after needs --stop-after")
    return a


def main(argv):
    a = parse_args(argv)
    try:
        traj = CsvTrajectory(a.csv) if a.csv else Ramp(a.r0)
    except (OSError, ValueError) as e:
        print(f"send_reference.py: {e}", file=sys.stderr)
        return 2
    duration = a.duration if a.duration is not None else traj.duration_s
    jump_at = a.jump_at if a.jump_at is not None else 0.5 * duration
    flags = 0 if a.no_velocity else FLAG_VELOCITY
    rng = random.Random(a.seed)
    period = 1.0 / a.rate
    dest = (a.host, a.port)
    sent = {"valid": 0, "bad_crc": 0, "garbage": 0, "replayed": 0}
    history = []  # recent valid datagrams, for --replay-old

    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        start = time.monotonic()
        k = 0  # send slot: trajectory time is k * period, silent slots included
        n = 0  # datagrams sent: the sequence advances by one per datagram
        silent_until = None
        while True:
            t = k * period
            if t > duration + 1e-9:
                break
            if a.stop_after is not None and t >= a.stop_after and silent_until is None:
                if a.resume_after is None:
                    break
                silent_until = a.stop_after + a.resume_after
            # Absolute schedule: sending time does not accumulate into drift.
            delay = start + t - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            k += 1
            if silent_until is not None and t < silent_until:
                continue
            n += 1
            r, rd = traj.sample(t)
            if a.jump_m and t >= jump_at:
                r = (r[0] + a.jump_m,) + tuple(r[1:])
            dgram = encode(a.start_seq + n - 1, time.monotonic_ns(), r, rd if flags else (0.0,) * 6, flags)
            if a.corrupt_crc and n % a.corrupt_crc == 0:
                sock.sendto(dgram[:-4] + struct.pack("<I", (zlib.crc32(dgram[:-4]) ^ 0xA5A5A5A5) & 0xFFFFFFFF), dest)
                sent["bad_crc"] += 1
            else:
                sock.sendto(dgram, dest)
                sent["valid"] += 1
            history.append(dgram)
            del history[:-11]
            if a.garbage and n % a.garbage == 0:
                junk = bytes(rng.getrandbits(8) for _ in range(rng.randint(0, 200)))
                sock.sendto(junk, dest)
                sent["garbage"] += 1
            if a.replay_old and n % a.replay_old == 0 and len(history) == 11:
                sock.sendto(history[0], dest)
                sent["replayed"] += 1
    if not a.quiet:
        print(f"send_reference.py: sent to {a.host}:{a.port}: " + ", ".join(f"{v} {k}" for k, v in sent.items()),
              file=sys.stderr)
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main(sys.argv[1:]))
    except KeyboardInterrupt:
        sys.exit(130)
