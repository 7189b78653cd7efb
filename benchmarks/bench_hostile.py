"""Hostile inputs against live usbl_driver and controller processes, and the driver's sustained ping rate.

The rig: ``usbl_driver`` (UDP input) and ``controller`` (waits for ``usbl/geometry``, steady clock) as
processes; this process sends consistent inputs (AHRS 100 Hz and DVL 10 Hz stamped on the system clock,
a UDP ping a second through the driver) and measures every wrench. Then, one after another, the fault
families: UDP fuzz (binary, 64 KB, NaN/Inf, unicode digits, wrong counts), NaN/huge/non-unit messages on
the controller's topics, hostile ``set_parameters`` on both nodes (gain upper bounds, read-only
``use_sim_time``), a mismatching ``usbl/geometry``, a far-future and a 30 s backward stamp, a 2 kHz flood
of inconsistent TDOAs from another process. For each: does a node exit, is a command non-finite, when
does homing (state ``homing`` and non-zero wrenches, held for ``HOLD_S``) resume after the fault ends;
during the flood, the share of AHRS samples answered by a wrench. Last, UDP pings at rising rates: the
highest rate the driver sustains without kernel drops, beside its ping check alone in this process
(the same run).

Usage: python benchmarks/bench_hostile.py [--quick]   (prints ``BENCH_JSON {...}`` last)
"""

from __future__ import annotations

import argparse
import bisect
import math
import os
import random
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
from suite.external import print_figures

REPO = Path(__file__).resolve().parents[1]
RESUME_TARGET_S = 2.0
HOLD_S = 1.0  # homing has resumed when it then holds this long [s]
ANSWERED_TARGET = 0.95
FLOOD_HZ = 2000.0


def _env() -> dict[str, str]:
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", PYTHONUNBUFFERED="1")
    env.pop("ROS_LOCALHOST_ONLY", None)
    env.setdefault("ROS_DOMAIN_ID", "64")
    env.setdefault("AMENT_PREFIX_PATH", sys.prefix)
    env["PYTHONPATH"] = os.pathsep.join([str(REPO), *filter(None, [env.get("PYTHONPATH")])])
    return env


def flood_main(seconds: float, rate: float) -> int:
    """The other process: ``usbl/tdoa`` at ``rate`` Hz of random, inconsistent TDOAs for ``seconds``."""
    import rclpy
    import rclpy.utilities
    from rclpy.node import Node

    from auv_homing_ros.interfaces import conversions as conv
    from auv_homing_ros.interfaces import topics
    from auv_homing_ros.settings.files import config_dir, load_array_file, preset_file

    rclpy.init()
    node = Node("bench_flood")
    array = load_array_file(preset_file("semi_spherical_17", config_dir() / "arrays"), 1500.0)
    pub = topics.USBL_TDOA.create_publisher(node)
    rng = np.random.default_rng(1)
    limit = np.linalg.norm(array.H_R, axis=1) / array.sound_speed  # each pair within its baseline
    msgs = [conv.build_tdoa(rng.uniform(-0.9, 0.9, limit.size) * limit) for _ in range(256)]
    deadline = time.monotonic() + 30.0
    while pub.get_subscription_count() < 1 and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.05)
    t0 = time.monotonic()
    print(f"flooding {t0:.6f}", flush=True)
    sent = 0
    while (now := time.monotonic()) < t0 + seconds:
        for _ in range(int((now - t0) * rate) - sent):
            pub.publish(msgs[sent % len(msgs)])
            sent += 1
        time.sleep(0.0005)
    t1 = time.monotonic()
    print(f"done {t1:.6f} {sent}", flush=True)
    node.destroy_node()
    rclpy.utilities.try_shutdown()
    return 0


class Rig:
    """The two node processes and this process's rclpy node: inputs out, wrenches, states, reports in."""

    def __init__(self) -> None:
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.node import Node
        from rclpy.qos import QoSProfile

        from auv_homing_ros.interfaces import conversions as conv
        from auv_homing_ros.interfaces import topics
        from auv_homing_ros.settings.files import config_dir, load_array_file, preset_file

        self.conv, self.topics = conv, topics
        arrays = config_dir() / "arrays"
        self.array = load_array_file(preset_file("semi_spherical_17", arrays), 1500.0)
        self.other_array = load_array_file(preset_file("tetrahedral_4", arrays), 1500.0)
        self.frames = conv.Frames.create("ned_frd")
        env = _env()
        os.environ.update({k: env[k] for k in ("ROS_AUTOMATIC_DISCOVERY_RANGE", "ROS_DOMAIN_ID")})
        self.procs: dict[str, subprocess.Popen[str]] = {}
        self.logs: dict[str, Any] = {}
        for name, params in (
            ("usbl_driver", {"input": "udp", "udp_port": "0", "diagnostics_period": "0.2"}),
            ("controller", {"use_sim_time": "false", "diagnostics_period": "0.2", "warn_period": "1.0"}),
        ):
            argv = [str(Path(sys.prefix) / "bin" / name), "--ros-args"]
            argv += ["--params-file", str(REPO / "config" / f"{name}.yaml")]
            argv += [a for k, v in params.items() for a in ("-p", f"{k}:={v}")]
            self.logs[name] = log = tempfile.TemporaryFile("w+")  # noqa: SIM115 - closed in close()
            self.procs[name] = subprocess.Popen(
                argv, env=env, stdout=log, stderr=subprocess.STDOUT, text=True
            )
        rclpy.init()
        self.node = Node("bench_hostile")
        self.executor = SingleThreadedExecutor()
        self.executor.add_node(self.node)
        sent = (topics.AHRS_IMU, topics.DVL_VELOCITY, topics.DVL_WATER_VELOCITY, topics.USBL_TDOA)
        self.pub = {
            t.name: t.create_publisher(self.node) for t in (*sent, topics.USBL_RANGE, topics.USBL_GEOMETRY)
        }
        self.wrenches: list[tuple[float, int, np.ndarray]] = []  # receipt (steady), stamp [ns], tau
        self.states: list[tuple[float, str]] = [(0.0, "")]
        self.reports: dict[str, Any] = {}
        self.ahrs_sent: list[tuple[float, int]] = []  # publish time (steady), stamp [ns]
        # Reliable and deep: a wrench lost on the way here must not count as an unanswered sample.
        wrench = topics.CONTROLLER_WRENCH
        deep = QoSProfile(depth=10_000)
        self.node.create_subscription(wrench.msg_class, wrench.name, self._on_wrench, deep)
        topics.CONTROLLER_STATE.create_subscription(self.node, self._on_state)
        topics.DIAGNOSTICS.create_subscription(self.node, self._on_diag)
        self._clients: dict[str, Any] = {}
        self.udp = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.udp.bind(("127.0.0.1", 0))
        self.ahrs_offset = self.dvl_offset = 0.0
        self.direction = np.array([0.8, 0.36, 0.48]) / np.linalg.norm([0.8, 0.36, 0.48])
        # For the driver's rate figures (the stamp does not matter there); the rig's own pings are
        # stamped when sent, on the clock of the AHRS and DVL (the controller's max_fix_age).
        self.ping_line = self._line(1.0, self.direction)
        self._k = 0
        self._next = self._next_ping = time.monotonic()
        self.pings_sent = 0  # the rig's own UDP pings (one a second)

    # -- bookkeeping ------------------------------------------------------------------------------
    def _on_wrench(self, msg: Any) -> None:
        tau = self.conv.parse_wrench(msg, self.frames.convention).tau
        self.wrenches.append((time.monotonic(), msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec, tau))

    def _on_state(self, msg: Any) -> None:
        word = self.conv.parse_state(msg)
        if word != self.states[-1][1]:
            self.states.append((time.monotonic(), word))

    def _on_diag(self, msg: Any) -> None:
        for s in self.conv.parse_diagnostic_array(msg):
            self.reports[s.name] = s

    def value(self, status: str, key: str, default: str = "0") -> str:
        s = self.reports.get(status)
        return default if s is None else str(s.values.get(key, default))

    def state_at(self, t: float) -> str:
        return next(w for s, w in reversed(self.states) if s <= t)

    def homing_after(self, t: float) -> float | None:
        """When homing resumed after ``t``: the receipt time of the first wrench after ``t`` from which
        every wrench for ``HOLD_S`` is non-zero and answered in state homing (a fault whose effect
        comes later, e.g. a stamp that makes every later sample stale, does not count as resumed)."""
        start: float | None = None
        for r, _, tau in self.wrenches[bisect.bisect_right(self.wrenches, t, key=lambda w: w[0]) :]:
            if not (np.any(tau != 0) and self.state_at(r) == "homing"):
                start = None
            elif start is None:
                start = r
            elif r - start >= HOLD_S:
                return start
        return None

    def log_tail(self, name: str, lines: int = 20) -> str:
        log = self.logs[name]
        log.seek(0)
        return "".join(log.readlines()[-lines:])

    def alive(self) -> dict[str, int | None]:
        return {n: p.poll() for n, p in self.procs.items()}

    # -- inputs -------------------------------------------------------------------------------------
    def _line(self, stamp: float, d: np.ndarray) -> bytes:
        from auv_homing_ros.devices.usbl_lines import format_ping_line

        return format_ping_line(stamp, 100.0 - self.array.receivers @ d / self.array.sound_speed).encode()

    @property
    def endpoint(self) -> tuple[str, int]:
        status = "usbl_driver: pings"
        return self.value(status, "udp_address", ""), int(self.value(status, "udp_port"))

    def send_udp(self, data: bytes) -> None:
        self.udp.sendto(data, self.endpoint)

    def step(self, ahrs_extra: float = 0.0, dvl_extra: float = 0.0, dvl: bool = False) -> None:
        """One 10 ms step of the sensors: AHRS, DVL every 10th (or if ``dvl``), a UDP ping a second."""
        c, t = self.conv, time.time()
        if dvl or self._k % 10 == 0:
            v_r = np.array([2.0, 0.0, 0.0])
            for name, v in (("dvl/velocity", v_r + np.array([0.0, -1.0, 0.0])), ("dvl/water_velocity", v_r)):
                self.pub[name].publish(c.build_twist(v, t + self.dvl_offset + dvl_extra, self.frames))
        if time.monotonic() >= self._next_ping and self.reports.get("usbl_driver: pings") is not None:
            self._next_ping = time.monotonic() + 1.0  # on wall time: skipped steps do not stretch it
            self.send_udp(self._line(t, self.direction))
            self.pings_sent += 1
        t_ahrs = t + self.ahrs_offset + ahrs_extra
        msg = c.build_imu(np.array([1.0, 0.0, 0.0, 0.0]), np.zeros(3), t_ahrs, self.frames)
        self.pub["ahrs/imu"].publish(msg)
        self.ahrs_sent.append((time.monotonic(), msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec))
        self._k += 1

    def run(
        self, seconds: float, until: Callable[[], bool] | None = None, each: Callable[[], None] | None = None
    ) -> bool:
        """Feed the sensors (and call ``each`` every step) for ``seconds``, or until ``until()``."""
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            if until is not None and until():
                return True
            if time.monotonic() >= self._next:
                self._next = max(self._next + 0.01, time.monotonic() - 0.05)
                self.step()
                if each is not None:
                    each()
            self.executor.spin_once(timeout_sec=max(0.0, min(0.005, self._next - time.monotonic())))
        return until() if until is not None else True

    def answered(self, t0: float, t1: float) -> tuple[int, int]:
        """(answered, sent) of the AHRS samples published in [t0, t1]."""
        stamps = {s for _, s, _ in self.wrenches}
        sent = [s for t, s in self.ahrs_sent if t0 <= t <= t1]
        return sum(s in stamps for s in sent), len(sent)

    def set_parameter(self, node: str, name: str, value: Any) -> tuple[bool, str]:
        from rclpy.parameter import Parameter
        from rclpy.parameter_client import AsyncParameterClient

        client = self._clients.get(node)
        if client is None:
            self._clients[node] = client = AsyncParameterClient(self.node, node)
            self.run(20.0, until=client.services_are_ready)
        future = client.set_parameters([Parameter(name, value=value)])
        self.run(20.0, until=future.done)
        result = future.result().results[0] if future.done() else None
        return (False, "no answer") if result is None else (bool(result.successful), str(result.reason))

    def close(self) -> dict[str, int]:
        codes = {}
        for name, p in self.procs.items():
            if p.poll() is None:
                p.send_signal(signal.SIGINT)
            try:
                codes[name] = p.wait(timeout=15.0)
            except subprocess.TimeoutExpired:
                p.kill()
                codes[name] = p.wait()
        import rclpy.utilities

        self.executor.remove_node(self.node)
        self.node.destroy_node()
        rclpy.utilities.try_shutdown()
        self.udp.close()
        for log in self.logs.values():
            log.close()
        return codes


# ------------------------------------------------------------------------------------------------
# The fault families


def driver_counts(rig: Rig, *keys: str) -> dict[str, int]:
    """Counters of the driver's last report."""
    return {k: int(rig.value("usbl_driver: pings", k)) for k in keys}


def since(rig: Rig, before: dict[str, int]) -> dict[str, int]:
    """The driver's counters since ``before``."""
    now = driver_counts(rig, *before)
    return {k: now[k] - v for k, v in before.items()}


def send_paced(rig: Rig, batch: list[bytes], per_step: int) -> float:
    """Send ``batch`` to the driver, ``per_step`` datagrams per 10 ms sensor step; the time it ended."""
    left = iter(batch)
    done = [False]

    def send() -> None:
        for _ in range(per_step):
            data = next(left, None)
            if data is None:
                done[0] = True
                return
            rig.send_udp(data)

    rig.run(120.0, until=lambda: done[0], each=send)
    return time.monotonic()


def udp_fuzz(rig: Rig, n: int) -> dict[str, Any]:
    """Five families of bad datagrams to the driver, paced, with the good pings going on."""
    rng = random.Random(7)
    tail = " ".join(["0.001"] * 17)
    tail16 = " ".join(["0.001"] * 16)
    byte_values = [b for b in range(256) if b not in b"\r\n\t "]  # one line, never blank
    non_finite = ["PING nan " + tail, "PING 1.0 " + " ".join(["nan"] * 17), "PING 1.0 1e999 " + tail16]
    non_finite.append("PING inf " + tail)
    unicode = ["PING １.０ " + tail, "PING 1.0 ٠٫٠٠١ " + tail16, "PING ¹ " + tail]  # float() takes these
    families: dict[str, Callable[[int], bytes]] = {
        "binary": lambda i: bytes(rng.choice(byte_values) for _ in range(64)),
        "64 KB": lambda i: b"PING 1.0 " + b"9" * 65_000,
        "NaN/Inf": lambda i: non_finite[i % 4].encode(),
        "unicode digits": lambda i: unicode[i % 3].encode(),
        "wrong counts": lambda i: ("PING 1.0 " + " ".join(["0.001"] * (16 if i % 2 else 18))).encode(),
    }
    out: dict[str, Any] = {}
    for family, make in families.items():
        before = driver_counts(rig, "rejected_total", "udp_kernel_drops", "pings_accepted")
        batch = [make(i) for i in range(n)]
        end = send_paced(rig, batch, 5 if len(batch[0]) < 1000 else 1)  # 500/s, the 64 KB ones 100/s
        counted = partial(_counted, rig, before, n)
        rig.run(10.0, until=counted)
        rig.run(1.5)  # a good ping after the family
        out[family] = {"sent": n, **since(rig, before), "end": end}
    return out


def _counted(rig: Rig, before: dict[str, int], n: int) -> bool:
    got = since(rig, before)
    return got["rejected_total"] + got["udp_kernel_drops"] >= n


def topic_fuzz(rig: Rig, n: int) -> dict[str, Any]:
    """NaN, huge and non-unit samples on every controller input, between the good ones."""
    c, f = rig.conv, rig.frames
    nan, big = math.nan, 1e300
    bad: list[tuple[str, Callable[[float], Any]]] = [
        ("ahrs/imu", lambda t: c.build_imu(np.array([nan, 0.0, 0.0, 0.0]), np.zeros(3), t, f)),
        ("ahrs/imu", lambda t: c.build_imu(np.array([2.0, 0.0, 0.0, 0.0]), np.zeros(3), t, f)),
        ("ahrs/imu", lambda t: c.build_imu(np.array([1.0, 0.0, 0.0, 0.0]), np.array([0.0, big, 0.0]), t, f)),
        ("dvl/velocity", lambda t: c.build_twist(np.array([nan, 0.0, 0.0]), t, f)),
        ("dvl/water_velocity", lambda t: c.build_twist(np.array([big, 0.0, 0.0]), t, f)),
        ("usbl/tdoa", lambda t: c.build_tdoa(np.full(rig.array.n_pairs, nan))),
        ("usbl/tdoa", lambda t: c.build_tdoa(np.full(rig.array.n_pairs, big))),
        ("usbl/tdoa", lambda t: c.build_tdoa(np.zeros(3))),
        ("usbl/range", lambda t: c.build_range(nan, t, f)),
        ("usbl/range", lambda t: c.build_range(-1.0, t, f)),
    ]
    k = [0]

    def send() -> None:
        topic, make = bad[k[0] % len(bad)]
        rig.pub[topic].publish(make(time.time() + 0.003))  # newer than the good sample of this step
        k[0] += 1

    start = time.monotonic()
    rig.run(60.0, until=lambda: k[0] >= n, each=send)
    return {"sent": k[0], "start": start, "end": time.monotonic()}


HOSTILE_PARAMETERS: list[tuple[str, str, Any]] = [
    ("controller", "K3", [1e308, 1e308]),
    ("controller", "K1", [0.0, 1e308, 1e-4]),
    ("controller", "k2", 1e308),
    ("controller", "desired_speed", 1e308),
    ("controller", "K3", [math.nan, 40.0]),
    ("controller", "k2", -1.0),
    ("controller", "K3", "forty"),
    ("controller", "use_sim_time", True),
    ("controller", "array", "tetrahedral_4"),
    ("controller", "stamp_skew", 1e9),
    ("controller", "ahrs_timeout", 1e9),
    ("controller", "no_such_parameter", 1.0),
    ("usbl_driver", "tdoa_tolerance", 1.0),
    ("usbl_driver", "use_sim_time", True),
    ("usbl_driver", "udp_address", "0.0.0.0"),
    ("usbl_driver", "udp_port", 1),
    ("usbl_driver", "warn_period", math.inf),
    ("usbl_driver", "array", "../../etc/passwd"),
]


@contextmanager
def fault(rig: Rig, rows: list[dict[str, Any]], name: str) -> Iterator[dict[str, Any]]:
    """Time one fault: the caller sets ``row["end"]`` when the fault ends; resumption is measured."""
    row: dict[str, Any] = {"fault": name, "start": time.monotonic()}
    yield row
    row.setdefault("end", time.monotonic())
    rig.run(RESUME_TARGET_S + 3.0, until=lambda: rig.homing_after(row["end"]) is not None)
    resumed = rig.homing_after(row["end"])
    row["resume_s"] = None if resumed is None else max(0.0, resumed - row["end"])
    during = [w for s, w in rig.states if row["start"] <= s <= row["end"]] + [rig.state_at(row["start"])]
    row["left_homing"] = any(w != "homing" for w in during)
    row["alive"] = all(code is None for code in rig.alive().values())
    rows.append(row)
    after = "never" if row["resume_s"] is None else f"{row['resume_s']:.3f} s"
    print(
        f"  {name:44} resumed {after} after it ended; left homing: {row['left_homing']}; "
        f"nodes alive: {row['alive']}",
        flush=True,
    )


def sustained_rate(rig: Rig, rates: list[float], seconds: float) -> list[dict[str, Any]]:
    """UDP pings at each offered rate: accepted, kernel drops, and whether the driver kept up."""
    out = []
    for rate in rates:
        before = driver_counts(rig, "pings_accepted", "udp_kernel_drops", "udp_datagrams")
        own = rig.pings_sent
        t0, sent = time.monotonic(), 0
        while (now := time.monotonic()) < t0 + seconds:
            for _ in range(int((now - t0) * rate) - sent):
                rig.send_udp(rig.ping_line)
                sent += 1
            rig.executor.spin_once(timeout_sec=0.0005)
        t_sent = time.monotonic()
        rig.run(30.0, until=partial(_through, rig, before, sent, own))
        got = since(rig, before)
        sent += rig.pings_sent - own  # with the rig's one a second
        lag = time.monotonic() - t_sent  # includes up to one report period (0.2 s)
        accepted, drops = got["pings_accepted"], got["udp_kernel_drops"]
        out.append({"offered": rate, "sent": sent, "accepted": accepted, "drops": drops, "lag_s": lag})
        print(
            f"  {rate:7.0f} pings/s offered: {sent} sent, {accepted} accepted, {drops} dropped by the "
            f"kernel, through {lag:.2f} s after the last",
            flush=True,
        )
        rig.run(1.0)
    return out


def _through(rig: Rig, before: dict[str, int], sent: int, own: int) -> bool:
    got = since(rig, before)
    return got["udp_datagrams"] + got["udp_kernel_drops"] >= sent + rig.pings_sent - own


def intake_rate(rig: Rig, n: int) -> float:
    """Lines per second of the driver's format and ping check alone (this process: no socket, no ROS)."""
    from auv_homing_ros.ros.usbl_driver import PingIntake, check_params

    intake = PingIntake(rig.array, check_params({}))
    t0 = time.perf_counter()
    for _ in range(n):
        intake.from_line(rig.ping_line)
    return n / (time.perf_counter() - t0)


# ------------------------------------------------------------------------------------------------


def flood(rig: Rig, seconds: float) -> dict[str, Any]:
    """The TDOA flood from another process; AHRS answered and states while it lasted."""
    before = int(rig.value("controller: tdoa", "rejected"))
    proc = subprocess.Popen(
        [sys.executable, __file__, "--flood-tdoa", str(seconds)],
        env=_env(),
        stdout=subprocess.PIPE,
        text=True,
    )
    lines: list[str] = []
    assert proc.stdout is not None
    reader = threading.Thread(target=lambda: lines.extend(proc.stdout or []), daemon=True)
    reader.start()
    rig.run(seconds + 90.0, until=lambda: proc.poll() is not None)  # the sensors go on meanwhile
    reader.join(timeout=5.0)
    start = next(float(ln.split()[1]) for ln in lines if ln.startswith("flooding"))
    _, end_text, sent_text = next(ln.split() for ln in lines if ln.startswith("done"))
    end, sent = float(end_text), int(sent_text)
    rig.run(1.0)  # the last answers
    return {
        "start": start,
        "end": end,
        "sent": sent,
        "answered": rig.answered(start, end),
        "rejected": int(rig.value("controller: tdoa", "rejected")) - before,
        "left_homing": any(w != "homing" for s, w in rig.states if start <= s <= end),
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer fuzz datagrams, a shorter flood and sweep")
    ap.add_argument("--flood-tdoa", type=float, metavar="SECONDS", help=argparse.SUPPRESS)
    ap.add_argument("--rate", type=float, default=FLOOD_HZ, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.flood_tdoa is not None:
        return flood_main(args.flood_tdoa, args.rate)
    n_fuzz, flood_s, sweep_s = (200, 4.0, 2.0) if args.quick else (1000, 10.0, 3.0)
    print(
        f"hostile inputs against live usbl_driver and controller (domain {_env()['ROS_DOMAIN_ID']}, "
        f"LOCALHOST); load average at start {os.getloadavg()[0]:.2f}",
        flush=True,
    )
    rig = Rig()
    rows: list[dict[str, Any]] = []
    try:
        if not rig.run(90.0, until=lambda: rig.homing_after(0.0) is not None):
            tails = "".join(rig.log_tail(n) for n in rig.procs)
            raise SystemExit(f"the controller never homed (exit codes {rig.alive()}):\n{tails}")
        quiet0 = time.monotonic()
        rig.run(3.0)
        base = rig.answered(quiet0, time.monotonic())

        print(
            "faults (homing resumed = non-zero wrenches in state homing for 1 s, from the first after the "
            "fault ended):",
            flush=True,
        )
        with fault(rig, rows, "UDP fuzz (5 families) to the driver") as row:
            fuzz = udp_fuzz(rig, n_fuzz)
            row["end"] = max(f["end"] for f in fuzz.values())
        with fault(rig, rows, "NaN/huge/non-unit messages on the topics") as row:
            topic = topic_fuzz(rig, 2 * n_fuzz)
            row["end"] = topic["end"]
        with fault(rig, rows, "hostile set_parameters (both nodes)") as row:
            refused = [(n, k, rig.set_parameter(n, k, v)) for n, k, v in HOSTILE_PARAMETERS]
        with fault(rig, rows, "mismatching usbl/geometry (2 s)") as row:
            rig.pub["usbl/geometry"].publish(rig.conv.build_geometry(rig.other_array, "tetrahedral_4"))
            geometry_safe = rig.run(5.0, until=lambda: rig.states[-1][1] == "safe")
            rig.run(2.0)
            rig.pub["usbl/geometry"].publish(rig.conv.build_geometry(rig.array, "semi_spherical_17"))
            row["end"] = time.monotonic()
        with fault(rig, rows, "AHRS and DVL stamped 1e6 s ahead (once)") as row:
            rig.step(ahrs_extra=1e6, dvl_extra=1e6, dvl=True)
            row["end"] = time.monotonic()
        with fault(rig, rows, "AHRS and DVL clocks step back 30 s") as row:
            rig.ahrs_offset = rig.dvl_offset = -30.0
            row["end"] = time.monotonic()
        rig.run(2.0)
        rig.ahrs_offset = rig.dvl_offset = 0.0  # forward again: newer stamps, accepted at once
        rig.run(2.0)
        with fault(rig, rows, f"{FLOOD_HZ:.0f} Hz inconsistent TDOAs from another process") as row:
            fl = flood(rig, flood_s)
            row["end"] = fl["end"]
        print("driver sustained ping rate (UDP, the controller subscribed to its TDOAs):", flush=True)
        sweep = sustained_rate(rig, [500.0, 1000.0, 2000.0, 3000.0, 4000.0, 6000.0], sweep_s)
        intake = intake_rate(rig, 20_000)
        alive_end = rig.alive()
    finally:
        codes = rig.close()
    report(rig, rows, fuzz, topic, refused, geometry_safe, fl, base, sweep, intake, alive_end, codes)
    return 0


def report(
    rig: Rig,
    rows: list[dict[str, Any]],
    fuzz: dict[str, Any],
    topic: dict[str, Any],
    refused: list[tuple[str, str, tuple[bool, str]]],
    geometry_safe: bool,
    fl: dict[str, Any],
    base: tuple[int, int],
    sweep: list[dict[str, Any]],
    intake: float,
    alive_end: dict[str, int | None],
    codes: dict[str, int],
) -> None:
    """Print the measurements, the targets and ``BENCH_JSON``."""
    nonfinite = sum(not np.all(np.isfinite(tau)) for _, _, tau in rig.wrenches)
    exits = sum(code is not None for code in alive_end.values())
    fuzz_sent = sum(f["sent"] for f in fuzz.values())
    fuzz_counted = sum(f["rejected_total"] + f["udp_kernel_drops"] for f in fuzz.values())
    fuzz_accepted = sum(f["pings_accepted"] for f in fuzz.values())
    n_refused = sum(not ok for _, _, (ok, _) in refused)
    # accepted > sent only by a rig ping accepted after the driver's report read as "before"
    kept_up = [r for r in sweep if r["drops"] == 0 and r["accepted"] >= r["sent"] and r["lag_s"] <= 0.5]
    sustained = max((r["offered"] for r in kept_up), default=0.0)
    top = sweep[-1]
    top_rate = top["accepted"] / (top["sent"] / top["offered"] + top["lag_s"])
    flood_s = fl["end"] - fl["start"]
    ratio, base_ratio = fl["answered"][0] / max(1, fl["answered"][1]), base[0] / max(1, base[1])

    print("\nUDP fuzz per family: sent, rejected, dropped by the kernel, good pings accepted meanwhile")
    for fam, f in fuzz.items():
        counts = (f["sent"], f["rejected_total"], f["udp_kernel_drops"], f["pings_accepted"])
        print(f"  {fam:15} " + " ".join(f"{x:6}" for x in counts))
    print(
        f"topic fuzz: {topic['sent']} bad messages; hostile set_parameters: {n_refused}/{len(refused)} "
        "refused"
    )
    for node, name, (ok, reason) in refused:
        print(f"  {'ACCEPTED' if ok else 'refused '} {node}.{name}: {reason[:100]}")
    print(f"a mismatching geometry gave safe: {geometry_safe}")
    print(
        f"flood: {fl['sent']} TDOAs in {flood_s:.2f} s ({fl['sent'] / flood_s:.0f}/s), {fl['rejected']} "
        "rejected by the controller (the others dropped from the sensor-data queues); left homing: "
        f"{fl['left_homing']}"
    )
    print(
        f"AHRS answered: {fl['answered'][0]}/{fl['answered'][1]} during the flood, {base[0]}/{base[1]} in 3 "
        "quiet seconds before the faults"
    )
    print(
        f"driver: sustains {sustained:.0f} pings/s without loss; {top_rate:.0f}/s accepted at "
        f"{top['offered']:.0f}/s offered; its format and ping check alone (this process): "
        f"{intake:.0f} lines/s"
    )
    print(
        f"node exits during the faults: {exits} {alive_end}; exit codes at the final SIGINT: {codes}; "
        f"non-finite wrenches: {nonfinite} of {len(rig.wrenches)}"
    )
    offered = ", ".join(f"{r['offered']:.0f}" for r in sweep)
    figures: list[dict[str, Any]] = [
        {"name": "node exits during the faults", "median": exits, "target": "0", "met": exits == 0},
        {
            "name": "non-finite wrenches",
            "median": nonfinite,
            "unit": f"of {len(rig.wrenches)}",
            "target": "0",
            "met": nonfinite == 0,
        },
        {
            "name": "AHRS samples answered during the TDOA flood",
            "median": 100 * ratio,
            "unit": "%",
            "baseline": {"quiet 3 s": f"{100 * base_ratio:.1f} %"},
            "target": ">= 95 %",
            "met": ratio >= ANSWERED_TARGET,
            "note": f"{fl['sent'] / flood_s:.0f} TDOAs/s for {flood_s:.1f} s",
        },
        {
            "name": "UDP fuzz datagrams rejected or dropped by the kernel",
            "median": fuzz_counted,
            "unit": f"of {fuzz_sent}",
            "target": "all",
            "met": fuzz_counted == fuzz_sent and fuzz_accepted > 0,
            "note": f"{fuzz_accepted} good pings accepted meanwhile",
        },
        {
            "name": "hostile set_parameters refused",
            "median": n_refused,
            "unit": f"of {len(refused)}",
            "target": "all",
            "met": n_refused == len(refused),
        },
    ]
    for row in rows:
        r = row["resume_s"]
        figures.append(
            {
                "name": f"homing resumed after: {row['fault']}",
                "median": "never" if r is None else r,
                "unit": "s",
                "target": f"<= {RESUME_TARGET_S:g} s",
                "met": r is not None and r <= RESUME_TARGET_S and row["alive"],
                "note": f"left homing during the fault: {row['left_homing']}",
            }
        )
    figures.append(
        {
            "name": "driver sustained ping rate (no kernel drop, kept up)",
            "median": sustained,
            "unit": "pings/s",
            "baseline": {"ping check alone": f"{intake:.0f} lines/s"},
            "note": f"offered {offered}/s; at {top['offered']:.0f}/s {top['drops']} of {top['sent']} dropped",
        }
    )
    print("\ntargets:")
    print_figures(figures)


if __name__ == "__main__":
    sys.exit(main())
