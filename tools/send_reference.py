#!/usr/bin/env python3
# Streams a reference trajectory to cms-ik over UDP as CMSR datagrams (docs/reference-stream.md),
# v1 or, with --key, signed v2, from a CSV or the paper-sec5 ramp, with optional faults for tests.
"""Send a desired cabin trajectory r_d to `cms-ik run --udp [ADDR:]PORT`.

One 120-byte CMSR v1 datagram per sample, at --rate (default 1/Ts = 1/12 ms),
or with --key FILE one 156-byte v2 datagram signed with HMAC-SHA-256 and
stamped with this host's CLOCK_REALTIME,
with the velocity fields filled in (unless --no-velocity). The trajectory is
either the built-in paper-sec5 ramp (r(q0) + t * 0.25 m/s along R) or a
recorded CSV (t_s,R_m,alpha_rad,z_m,roll_rad,pitch_rad,yaw_rad[,dR_m_s,...]),
sampled at the send times by linear interpolation like `cms-ik simulate`.
The sender exits when the trajectory ends (or at --stop-after), after which
the receiver times out: that is the normal end of a streamed run.
"""

import argparse
import csv
import hashlib
import hmac
import json
import math
import os
import random
import signal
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


# Version 2: the v1 fields, the sender's wall-clock time (ns since the epoch) at 116, and
# the HMAC-SHA-256 of bytes 0..123 at 124.
VERSION2 = 2
V2_SIZE = 156
V2_SIGNED = 124
KEY_BYTES = 32


def encode_v2(key, seq, t_ns, r, rd, flags=FLAG_VELOCITY, wall_ns=None):
    wall = time.time_ns() if wall_ns is None else wall_ns
    body = BODY.pack(MAGIC, VERSION2, flags, seq & 0xFFFFFFFF, t_ns & 0xFFFFFFFFFFFFFFFF, *r, *rd)
    body += struct.pack("<Q", wall & 0xFFFFFFFFFFFFFFFF)
    assert len(body) == V2_SIGNED
    return body + hmac.new(key, body, hashlib.sha256).digest()


def load_key(path):
    """The 32-byte key of a key file (64 hex digits), refused like the receiver refuses it."""
    mode = os.stat(path).st_mode
    if mode & 0o077:
        raise ValueError(f"key file '{path}': mode {mode & 0o7777:04o} lets group or others access the key, "
                         f"expected 0600 or stricter (chmod 600 '{path}')")
    with open(path) as f:
        text = f.read().rstrip()
    try:
        key = bytes.fromhex(text) if len(text) == 2 * KEY_BYTES else b""
    except ValueError:
        key = b""
    if len(key) != KEY_BYTES:
        raise ValueError(f"key file '{path}': expected 64 hex digits (32 bytes)")
    return key


# The forged datagrams of --forge, each named after the receiver counter it must land in. All but
# replay carry r_d moved by FORGE_OFFSET_M, so that a forged sample reaching r_d shows in the log.
FORGE_KINDS = {"wrong_key": "bad_tag", "tampered": "bad_tag", "unsigned": "bad_tag", "replay": "stale_sequence",
               "stale_time": "stale_time", "future_time": "future_time", "v1": "version_not_allowed",
               "wrong_length": "wrong_size"}
FORGE_OFFSET_M = 5.0
WRONG_KEY = bytes(range(0x40, 0x40 + KEY_BYTES))


def forge(kind, key, seq, r, rd, flags, last_valid, time_offset_s, i):
    """One forged datagram of `kind` for the slot of sequence `seq`, and its counter."""
    moved = (r[0] + FORGE_OFFSET_M, r[1], r[2] + FORGE_OFFSET_M) + tuple(r[3:])
    t_ns = time.monotonic_ns()
    if kind == "replay":
        return last_valid, FORGE_KINDS[kind]
    if kind == "wrong_key":
        d = encode_v2(WRONG_KEY if key != WRONG_KEY else bytes(KEY_BYTES), seq, t_ns, moved, rd, flags)
    elif kind == "tampered":
        # Signed, then one byte of r_d changed in transit (a different byte each time).
        d = bytearray(encode_v2(key, seq, t_ns, r, rd, flags))
        d[20 + (i % 48)] ^= 0x40
        d = bytes(d)
    elif kind == "unsigned":
        d = encode_v2(key, seq, t_ns, moved, rd, flags)[:V2_SIGNED] + bytes(32)
    elif kind in ("stale_time", "future_time"):
        shift = int(time_offset_s * 1e9) * (-1 if kind == "stale_time" else 1)
        d = encode_v2(key, seq, t_ns, moved, rd, flags, wall_ns=time.time_ns() + shift)
    elif kind == "v1":
        d = encode(seq, t_ns, moved, rd, flags)
    elif kind == "wrong_length":
        d = encode_v2(key, seq, t_ns, moved, rd, flags)
        d = (d[:-1], d + b"\0")[i % 2]
    else:
        raise ValueError(kind)
    return d, FORGE_KINDS[kind]


class Ramp:
    """paper-sec5: r0 + t v with v = 0.25 m/s along R (scenarios.cpp), or another speed."""

    def __init__(self, r0, speed_m_s=SEC5_SPEED_M_S):
        self.r0 = tuple(r0)
        self.speed_m_s = speed_m_s
        self.duration_s = SEC5_DURATION_S

    def sample(self, t):
        v = (self.speed_m_s, 0.0, 0.0, 0.0, 0.0, 0.0)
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


# The malformed datagrams of --garbage-rate, in turn, each named by the receiver counter
# (reference-stream.md) it must land in: every field is right except the one that is wrong, so
# that exactly that check rejects it.
GARBAGE_KINDS = ("random", "wrong_size", "bad_magic", "bad_version", "unknown_flags", "bad_crc", "non_finite")
NON_FINITE = (float("nan"), float("inf"), float("-inf"))


def with_crc(body):
    return body + struct.pack("<I", zlib.crc32(body) & 0xFFFFFFFF)


def random_junk(rng):
    """Random bytes of random length, and the receiver counter they must land in."""
    junk = bytearray(rng.getrandbits(8) for _ in range(rng.randint(0, 200)))
    if len(junk) != DATAGRAM_SIZE:
        return bytes(junk), "wrong_size"
    if junk[:4] == MAGIC:  # 1 in 2^32: keep the classification exact anyway
        junk[0] ^= 0xFF
    return bytes(junk), "bad_magic"


def garbage(kind, rng, valid, i):
    """One malformed datagram of `kind` derived from the valid datagram `valid`, and its counter."""
    body = bytearray(valid[:-4])
    if kind == "random":
        return random_junk(rng)
    if kind == "wrong_size":
        # A whole valid datagram one byte short, one byte long, or empty, in turn.
        return (valid[:-1], valid + b"\0", b"")[i % 3], "wrong_size"
    if kind == "bad_magic":
        body[0:4] = b"CMSX"
        return with_crc(bytes(body)), "bad_magic"
    if kind == "bad_version":
        body[4:6] = struct.pack("<H", 2)
        return with_crc(bytes(body)), "bad_version"
    if kind == "unknown_flags":
        body[6:8] = struct.pack("<H", FLAG_VELOCITY | 0x8000)
        return with_crc(bytes(body)), "unknown_flags"
    if kind == "bad_crc":
        return bytes(body) + struct.pack("<I", (zlib.crc32(bytes(body)) ^ 0x5A5A5A5A) & 0xFFFFFFFF), "bad_crc"
    if kind == "non_finite":
        # One of the twelve numbers, in turn, NaN, +inf or -inf, with a correct CRC.
        field = i % 12
        struct.pack_into("<d", body, 20 + 8 * field, NON_FINITE[i % 3])
        return with_crc(bytes(body)), "non_finite"
    raise ValueError(kind)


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


def two_floats(text):
    parts = text.split(",")
    if len(parts) != 2:
        raise argparse.ArgumentTypeError("expected FROM,TO (seconds)")
    lo, hi = float(parts[0]), float(parts[1])
    if not 0.0 <= lo < hi:
        raise argparse.ArgumentTypeError(f"expected 0 <= FROM < TO, got {text}")
    return lo, hi


def parse_args(argv):
    p = argparse.ArgumentParser(
        prog="send_reference.py",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="Fault modes (N = every Nth datagram, counted from 1; they combine):\n"
        "  --corrupt-crc N   the Nth, 2Nth, ... datagram is sent with a wrong CRC (its sample is lost)\n"        "                    (with --key: a wrong tag instead, counted as bad_tag)\n"
        "  --garbage N       after every Nth datagram, one extra datagram of random bytes and length\n"
        "  --replay-old N    after every Nth datagram, a resend of the one 10 sequence numbers back\n"
        "  --stop-after S    go silent S seconds in (exit, or resume with --resume-after)\n"
        "  --jump-m D        add D metres to R from --jump-at on (a discontinuous, untrusted stream)\n"
        "  --garbage-rate HZ a second stream of malformed datagrams, HZ on average, in a burst before\n"
        "                    each valid datagram (one wake-up per sample: light on UML's one CPU), each\n"
        "                    wrong in one way, in turn: random bytes, wrong size, magic, version, flags,\n"
        "                    CRC, a non-finite number (--garbage-kinds to choose)\n"
        "  --forge K1,K2     with --key: after every --forge-every Nth datagram one forged datagram, of\n"
        "                    the kinds in turn: wrong_key, tampered, unsigned (zero tag), replay (the last\n"
        "                    one again), stale_time/future_time (--forge-time-offset), v1, wrong_length\n"
        "--report FILE: what was sent, under the receiver's counter names (summary reference_input),\n"
        'as JSON: {"sent": {...}, "expect": {"accepted": 250, "bad_crc": 36, "stale_sequence": 0, ...}}.\n'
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
    p.add_argument("--speed", type=float, default=SEC5_SPEED_M_S, metavar="M_S",
                   help=f"speed of the paper-sec5 ramp along R (default {SEC5_SPEED_M_S}; 0 holds r0)")
    p.add_argument("--garbage-rate", type=positive_float, metavar="HZ",
                   help="malformed datagrams per second, between the valid ones (see fault modes)")
    p.add_argument("--garbage-window", type=two_floats, metavar="FROM,TO",
                   help="send the --garbage-rate datagrams only from FROM to TO s of trajectory time")
    p.add_argument("--garbage-kinds", default=",".join(GARBAGE_KINDS), metavar="K1,K2,...",
                   help="kinds of --garbage-rate, sent in turn (default all: " + ",".join(GARBAGE_KINDS) + ")")
    p.add_argument("--start-delay", type=float, default=0.0, metavar="S",
                   help="wait S seconds before the first datagram (a receiver that is still starting)")
    p.add_argument("--key", metavar="FILE",
                   help="sign: version 2 datagrams with an HMAC-SHA-256 tag under the key in FILE (64 hex digits)")
    p.add_argument("--forge", metavar="K1,K2,...", help="with --key: forged datagrams, see fault modes (" +
                   ",".join(FORGE_KINDS) + ")")
    p.add_argument("--forge-every", type=positive_int, default=3, metavar="N",
                   help="one --forge datagram after every Nth valid one (default 3)")
    p.add_argument("--forge-time-offset", type=positive_float, default=5.0, metavar="S",
                   help="how far stale_time/future_time are off this host's clock (default 5 s)")
    p.add_argument("--report", metavar="FILE", help="write the counts the receiver should see, as JSON")
    p.add_argument("--ready-file", metavar="FILE",
                   help="create FILE once loaded, before waiting for the receiver (a harness starts it then)")
    p.add_argument("--wait-sync", metavar="IFACE",
                   help="with --wait-receiver: then also wait for the first CANopen SYNC (ID 0x080) on the "
                   "SocketCAN interface IFACE, i.e. until the controller's cycle runs (tests on vcan0)")
    p.add_argument("--wait-receiver", type=positive_float, metavar="S",
                   help="first wait up to S s until a local socket is bound to --port (/proc/net/udp), so that "
                   "nothing is sent before the receiver listens; exit 3 if none is")
    p.add_argument("--seed", type=int, default=1, help="random seed of --garbage and --garbage-rate (default 1)")
    p.add_argument("--quiet", action="store_true", help="no summary line on stderr at the end")
    a = p.parse_args(argv)
    if not 0 < a.port < 65536:
        p.error(f"--port {a.port}: expected 1..65535")
    if not 0 <= a.start_seq <= 0xFFFFFFFF:
        p.error(f"--start-seq {a.start_seq}: expected 0..4294967295")
    if a.resume_after is not None and a.stop_after is None:
        p.error("--resume-after needs --stop-after")
    kinds = a.garbage_kinds.split(",")
    bad = [k for k in kinds if k not in GARBAGE_KINDS]
    if bad or not kinds:
        p.error(f"--garbage-kinds: unknown {','.join(bad)}; expected some of {','.join(GARBAGE_KINDS)}")
    a.garbage_kinds = kinds
    if a.key is None and a.forge:
        p.error("--forge needs --key")
    if a.key is not None and a.garbage_rate:
        p.error("--garbage-rate makes v1 datagrams; it does not combine with --key")
    a.forge = a.forge.split(",") if a.forge else []
    bad = [k for k in a.forge if k not in FORGE_KINDS]
    if bad:
        p.error(f"--forge: unknown {','.join(bad)}; expected some of {','.join(FORGE_KINDS)}")
    if not (a.start_delay >= 0.0 and math.isfinite(a.start_delay)):
        p.error(f"--start-delay {a.start_delay}: expected seconds >= 0")
    return a


def port_bound(port):
    """Whether a local UDP socket is bound to `port` (Linux /proc/net/udp and udp6)."""
    for table in ("/proc/net/udp", "/proc/net/udp6"):
        try:
            with open(table) as f:
                next(f)
                for line in f:
                    local = line.split()[1]  # ADDR:PORT in hex
                    if int(local.rsplit(":", 1)[1], 16) == port:
                        return True
        except (OSError, StopIteration, IndexError, ValueError):
            continue
    return False


def sync_socket(iface):
    """A SocketCAN socket that receives only SYNC frames (standard ID 0x080) of `iface`."""
    s = socket.socket(socket.PF_CAN, socket.SOCK_RAW, socket.CAN_RAW)
    s.setsockopt(socket.SOL_CAN_RAW, socket.CAN_RAW_FILTER, struct.pack("=II", 0x080, 0x7FF | socket.CAN_EFF_FLAG))
    s.bind((iface,))
    return s


def wait_for_sync(s, give_up):
    """Blocks until a SYNC frame arrives on the sync_socket `s`, or the monotonic time give_up."""
    left = give_up - time.monotonic()
    if left <= 0:
        return False
    s.settimeout(left)
    try:
        s.recv(16)
        return True
    except socket.timeout:
        return False


def warm_up(a, rng_seed):
    """Runs every code path of the send loop once, sending nothing.

    Inside User-Mode Linux the first touch of a page of the interpreter or of a library is a read
    from the host's file system that holds up the whole (single-CPU) kernel, the controller's
    cycle included: better all of them before the controller starts than during its run."""
    rng = random.Random(rng_seed)
    d = encode(0, time.monotonic_ns(), PAPER_R0, (0.0,) * 6)
    encode_v2(WRONG_KEY, 0, time.monotonic_ns(), PAPER_R0, (0.0,) * 6)
    for i, kind in enumerate(GARBAGE_KINDS):
        garbage(kind, rng, d, i)
    random_junk(rng)
    struct.pack("<I", zlib.crc32(d[:-4]) ^ 0xA5A5A5A5)
    json.dumps({"x": 1}, indent=1)
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        try:
            s.sendto(b"", ("127.0.0.1", 9))  # the discard port: nobody there, the receiver sees nothing
        except OSError:
            pass
    time.sleep(0.001)
    port_bound(a.port)


def main(argv):
    a = parse_args(argv)
    try:
        traj = CsvTrajectory(a.csv) if a.csv else Ramp(a.r0, a.speed)
        key = load_key(a.key) if a.key else None
    except (OSError, ValueError) as e:
        print(f"send_reference.py: {e}", file=sys.stderr)
        return 2
    duration = a.duration if a.duration is not None else traj.duration_s
    jump_at = a.jump_at if a.jump_at is not None else 0.5 * duration
    flags = 0 if a.no_velocity else FLAG_VELOCITY
    rng = random.Random(a.seed)
    period = 1.0 / a.rate
    g_period = 1.0 / a.garbage_rate if a.garbage_rate else None
    dest = (a.host, a.port)
    sent = {"valid": 0, "bad_crc": 0, "bad_tag": 0, "garbage": 0, "replayed": 0, "forged": 0}
    # What the receiver should count, under its summary names (reference_input.counters).
    expect = {"accepted": 0, "wrong_size": 0, "bad_magic": 0, "bad_version": 0, "unknown_flags": 0, "bad_crc": 0,
              "non_finite": 0, "stale_sequence": 0, "bad_tag": 0, "stale_time": 0, "future_time": 0,
              "version_not_allowed": 0}
    forged_n = 0  # --forge datagrams sent: the kind advances in turn
    history = []  # recent valid datagrams, for --replay-old

    def sample(t):
        r, rd = traj.sample(t)
        if a.jump_m and t >= jump_at:
            r = (r[0] + a.jump_m,) + tuple(r[1:])
        return r, (rd if flags else (0.0,) * 6)

    def sleep_until(when):
        delay = when - time.monotonic()
        if delay > 0:
            time.sleep(delay)

    # SIGTERM (a test harness ending the sender) still writes the report of what went out.
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))
    can = sync_socket(a.wait_sync) if a.wait_sync and a.wait_receiver else None
    if a.ready_file:
        warm_up(a, a.seed)
        open(a.ready_file, "w").close()
    if a.wait_receiver:
        give_up = time.monotonic() + a.wait_receiver
        while not port_bound(a.port):
            if time.monotonic() > give_up:
                print(f"send_reference.py: no receiver bound to UDP port {a.port} after {a.wait_receiver} s",
                      file=sys.stderr)
                return 3
            time.sleep(0.01)
        if can is not None:
            synced = wait_for_sync(can, give_up)
            can.close()  # it would go on queueing every SYNC
            if not synced:
                print(f"send_reference.py: no SYNC on {a.wait_sync} within {a.wait_receiver} s", file=sys.stderr)
                return 3
    try:
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
            if a.start_delay > 0:
                time.sleep(a.start_delay)
            start = time.monotonic()
            k = 0  # send slot: trajectory time is k * period, silent slots included
            n = 0  # datagrams sent: the sequence advances by one per datagram
            g = 0  # --garbage-rate datagrams sent (slot g is due at g * g_period)
            silent_until = None
            while True:
                t = k * period
                if t > duration + 1e-9:
                    break
                if a.stop_after is not None and t >= a.stop_after and silent_until is None:
                    if a.resume_after is None:
                        break
                    silent_until = a.stop_after + a.resume_after
                silent = silent_until is not None and t < silent_until
                # The garbage due before this slot (HZ on average), silent with the stream. Sent in one
                # burst just before the valid datagram rather than each at its own time: one wake-up
                # per slot keeps the sender's own load (a system call is costly inside UML) low.
                while g_period is not None and g * g_period < t:
                    tg = g * g_period
                    g += 1
                    if silent_until is not None and tg >= a.stop_after and tg < silent_until:
                        continue
                    if a.garbage_window and not a.garbage_window[0] <= tg < a.garbage_window[1]:
                        continue
                    r, rd = sample(tg)
                    kind = a.garbage_kinds[(g - 1) % len(a.garbage_kinds)]
                    bad, counter = garbage(kind, rng, encode(a.start_seq + n, time.monotonic_ns(), r, rd, flags),
                                           (g - 1) // len(a.garbage_kinds))
                    sock.sendto(bad, dest)
                    expect[counter] += 1
                    sent["garbage"] += 1
                # Absolute schedule: sending time does not accumulate into drift.
                sleep_until(start + t)
                k += 1
                if silent:
                    continue
                n += 1
                r, rd = sample(t)
                if key is not None:
                    dgram = encode_v2(key, a.start_seq + n - 1, time.monotonic_ns(), r, rd, flags)
                else:
                    dgram = encode(a.start_seq + n - 1, time.monotonic_ns(), r, rd, flags)
                if key is not None and a.corrupt_crc and n % a.corrupt_crc == 0:
                    sock.sendto(dgram[:-1] + bytes([dgram[-1] ^ 0x01]), dest)  # the tag is the check
                    sent["bad_tag"] += 1
                    expect["bad_tag"] += 1
                elif a.corrupt_crc and n % a.corrupt_crc == 0:
                    sock.sendto(dgram[:-4] + struct.pack("<I", (zlib.crc32(dgram[:-4]) ^ 0xA5A5A5A5) & 0xFFFFFFFF),
                                dest)
                    sent["bad_crc"] += 1
                    expect["bad_crc"] += 1
                else:
                    sock.sendto(dgram, dest)
                    sent["valid"] += 1
                    expect["accepted"] += 1
                history.append(dgram)
                del history[:-11]
                if a.garbage and n % a.garbage == 0:
                    junk, counter = random_junk(rng)
                    sock.sendto(junk, dest)
                    sent["garbage"] += 1
                    expect[counter] += 1
                if a.forge and n % a.forge_every == 0:
                    kind = a.forge[forged_n % len(a.forge)]
                    # The slot of the next valid datagram: were a forgery taken, that one would be stale.
                    bad, counter = forge(kind, key, a.start_seq + n, r, rd, flags, dgram, a.forge_time_offset,
                                         forged_n // len(a.forge))
                    forged_n += 1
                    sock.sendto(bad, dest)
                    sent["forged"] += 1
                    expect[counter] += 1
                if a.replay_old and n % a.replay_old == 0 and len(history) == 11:
                    sock.sendto(history[0], dest)
                    sent["replayed"] += 1
                    expect["stale_sequence"] += 1
    finally:
        if a.report:
            with open(a.report, "w") as f:
                json.dump({"sent": sent, "expect": expect}, f, indent=1)
                f.write("\n")
        if not a.quiet:
            print(f"send_reference.py: sent to {a.host}:{a.port}: " + ", ".join(f"{v} {k}" for k, v in sent.items()),
                  file=sys.stderr)
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main(sys.argv[1:]))
    except KeyboardInterrupt:
        sys.exit(130)
