"""Helpers shared by the MCAP log tests: synthetic logs, child processes, bounded waits."""

from __future__ import annotations

import contextlib
import os
import random
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import serialize_message

from auv_homing_ros.interfaces import topics
from auv_homing_ros.interfaces.msgtypes import message_class
from auv_homing_ros.interfaces.topics import PACKAGE_TOPICS, resolve_topic
from auv_homing_ros.log.qos import profiles_to_yaml
from auv_homing_ros.log.recover import salvage
from auv_homing_ros.log.writer import McapLogWriter

HERE = Path(__file__).resolve().parent


def sample_message(type_name: str, i: int) -> Any:
    """A message of ``type_name`` with a few fields depending on ``i`` (so messages differ)."""
    msg = message_class(type_name)()
    if hasattr(msg, "header"):
        msg.header.stamp.sec = 1000 + i
        msg.header.frame_id = f"frame_{i}"
    if type_name == "std_msgs/msg/Float64MultiArray":
        msg.data = [float(i), -2.5e-4, 1e-6 * i]
    elif type_name == "std_msgs/msg/String":
        msg.data = f'{{"i": {i}}}'
    elif type_name == "sensor_msgs/msg/Imu":
        msg.orientation.w = 1.0
        msg.angular_velocity.z = 0.01 * i
    elif type_name == "geometry_msgs/msg/TwistWithCovarianceStamped":
        msg.twist.twist.linear.x = 1.0 + 0.1 * i
    elif type_name == "geometry_msgs/msg/WrenchStamped":
        msg.wrench.force.x = 10.0 + i
        msg.wrench.torque.z = -0.5 * i
    elif type_name == "geometry_msgs/msg/Vector3Stamped":
        msg.vector.x = 1.0
    elif type_name == "nav_msgs/msg/Odometry":
        msg.pose.pose.position.z = 50.0 + i
    elif type_name == "rosgraph_msgs/msg/Clock":
        msg.clock.sec = i
    elif type_name == "diagnostic_msgs/msg/DiagnosticArray":
        status = message_class("diagnostic_msgs/msg/DiagnosticStatus")()
        status.name = f"node_{i}"
        msg.status = [status]
    return msg


def default_qos_yaml(transient_local: bool = False) -> str:
    profile = QoSProfile(
        depth=10,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if transient_local else DurabilityPolicy.VOLATILE,
    )
    return profiles_to_yaml([profile])


def write_package_log(
    path: Path, per_topic: int = 5, t0_ns: int = 1_700_000_000_000_000_000
) -> dict[str, list[Any]]:
    """A log with ``per_topic`` messages on every package topic; returns {topic: [(log_ns, msg)]}."""
    written: dict[str, list[Any]] = {}
    with McapLogWriter(path) as writer:
        for spec in PACKAGE_TOPICS:
            topic = resolve_topic(spec.name)
            writer.add_topic(topic, spec.type, offered_qos_profiles=default_qos_yaml(spec.transient_local))
            written[topic] = []
        for i in range(per_topic):
            for k, spec in enumerate(PACKAGE_TOPICS):
                topic = resolve_topic(spec.name)
                msg = sample_message(spec.type, i)
                t = t0_ns + i * 100_000_000 + k * 1_000_000
                writer.write(topic, serialize_message(msg), t, t - 500)
                written[topic].append((t, msg))
    return written


def write_timeline_log(
    path: Path,
    seconds: float,
    seed: int = 7,
    t0_ns: int = 1_700_000_000_000_000_000,
    gaps_ms: tuple[int, int] = (50, 150),
) -> None:
    """A replay test log: /ahrs/imu and /usbl/tdoa events ``gaps_ms`` apart (uniform) over ``seconds``,
    plus a latched /usbl/geometry at the start. Gaps are ≥ 50 ms, so 10 % timing is measurable."""
    rng = random.Random(seed)
    with McapLogWriter(path) as writer:
        writer.add_topic(topics.AHRS_IMU.fqn, topics.AHRS_IMU.type, offered_qos_profiles=default_qos_yaml())
        writer.add_topic(topics.USBL_TDOA.fqn, topics.USBL_TDOA.type, offered_qos_profiles=default_qos_yaml())
        writer.add_topic(
            topics.USBL_GEOMETRY.fqn,
            topics.USBL_GEOMETRY.type,
            offered_qos_profiles=default_qos_yaml(transient_local=True),
        )
        writer.write(
            topics.USBL_GEOMETRY.fqn, serialize_message(sample_message("std_msgs/msg/String", 0)), t0_ns
        )
        t, i = t0_ns + 50_000_000, 0
        while t < t0_ns + seconds * 1e9:
            if i % 10 == 9:
                writer.write(
                    topics.USBL_TDOA.fqn,
                    serialize_message(sample_message("std_msgs/msg/Float64MultiArray", i)),
                    t,
                )
            else:
                writer.write(
                    topics.AHRS_IMU.fqn, serialize_message(sample_message("sensor_msgs/msg/Imu", i)), t
                )
            t += rng.randint(gaps_ms[0] * 1_000_000, gaps_ms[1] * 1_000_000)
            i += 1


def salvaged_counts(path: Path) -> dict[str, int]:
    """Messages per topic readable so far from a file being written (or truncated)."""
    counts: dict[str, int] = {}
    if not path.exists() or path.stat().st_size < 8:
        return counts
    for _schema, channel, _message in salvage(path):
        counts[channel.topic] = counts.get(channel.topic, 0) + 1
    return counts


def wait_until(predicate: Callable[[], bool], timeout: float, interval: float = 0.05) -> bool:
    """Poll ``predicate`` until it is true or ``timeout`` seconds passed; return its last value."""
    deadline = time.monotonic() + timeout
    while True:
        if predicate():
            return True
        if time.monotonic() > deadline:
            return False
        time.sleep(interval)


class Processes:
    """Child processes of one test; :meth:`cleanup` kills (by pid) and reaps whatever still runs."""

    def __init__(self, tmp: Path) -> None:
        self.tmp = tmp
        self.procs: list[subprocess.Popen[bytes]] = []

    def start(self, name: str, args: list[str]) -> subprocess.Popen[bytes]:
        out = open(self.tmp / f"{name}.out", "wb")  # noqa: SIM115 - closed with the process
        err = open(self.tmp / f"{name}.err", "wb")  # noqa: SIM115
        proc = subprocess.Popen([sys.executable, *args], stdout=out, stderr=err, env=os.environ.copy())
        out.close()
        err.close()
        self.procs.append(proc)
        return proc

    def output(self, name: str) -> str:
        return (self.tmp / f"{name}.out").read_text()

    def errors(self, name: str) -> str:
        return (self.tmp / f"{name}.err").read_text()

    def cleanup(self) -> None:
        for proc in self.procs:
            if proc.poll() is None:
                proc.kill()
            with contextlib.suppress(subprocess.TimeoutExpired):
                proc.wait(timeout=10)


@contextlib.contextmanager
def processes(tmp: Path) -> Iterator[Processes]:
    procs = Processes(tmp)
    try:
        yield procs
    finally:
        procs.cleanup()


def stop(proc: subprocess.Popen[bytes], sig: int = signal.SIGTERM, timeout: float = 20.0) -> int:
    """Send ``sig`` to ``proc`` and wait (bounded) for it to exit; returns its exit status."""
    proc.send_signal(sig)
    return proc.wait(timeout=timeout)


def recorder_args(output: Path, *extra: str) -> list[str]:
    return ["-m", "auv_homing_ros.ros.recorder", "--ros-args", "-p", f"output:={output}", *extra]


def write_sil_like_log(
    path: Path, seconds: float = 3.0, t0_ns: int = 1_700_000_000_000_000_000
) -> list[dict[str, Any]]:
    """A SIL-like log made with the core and a wall-clock controller: simulated vehicle, TDOA at 10 Hz,
    DVL at 10 Hz, AHRS at 100 Hz, and on every AHRS sample the wrench the controller node computes
    on the steady clock: the supervisor and law fed each message at its receive time (its log time),
    the ping stamped with it and held until the next AHRS sample, as the node does. Returns, per
    wrench, the law's inputs (Δ_eq held from the last ping, v, v_r, ω, R), its τ, z2, d and stamp [s]."""
    from auv_homing_ros.core.control import HomingController
    from auv_homing_ros.core.geometry import rot_from_quat
    from auv_homing_ros.interfaces import conversions as cv
    from auv_homing_ros.settings.scenario import load_scenario
    from auv_homing_ros.simulation.closed_loop import measure_tdoa, rk4_step
    from auv_homing_ros.simulation.run import initial_state, truth_of
    from auv_homing_ros.supervision.feed import CommandTiming, HeldPing
    from auv_homing_ros.supervision.supervisor import Supervisor, SupervisorParams

    class RecordingLaw(HomingController):
        """The law, keeping the inputs of its last evaluation."""

        def compute(self, *inputs: Any) -> Any:
            self.inputs = tuple(np.array(x, dtype=float) for x in inputs)
            return super().compute(*inputs)

    scn = load_scenario("paper_section6")
    law = RecordingLaw(scn.array.model, scn.vehicle, scn.gains)
    sup = Supervisor(scn.array, law, SupervisorParams(scn.settings(*SupervisorParams.GROUPS)))
    timing = CommandTiming()
    truth = truth_of(scn)
    frames = cv.Frames.create("ned_frd")
    x = initial_state(scn)
    dt = 0.01
    wrenches: list[dict[str, Any]] = []
    logged = (
        topics.USBL_GEOMETRY,
        topics.USBL_TDOA,
        topics.DVL_VELOCITY,
        topics.DVL_WATER_VELOCITY,
        topics.AHRS_IMU,
        topics.CONTROLLER_WRENCH,
        topics.SIM_GROUND_TRUTH,
    )
    with McapLogWriter(path) as w:
        for spec in logged:
            w.add_topic(spec.fqn, spec.type, offered_qos_profiles=default_qos_yaml(spec.transient_local))
        w.write(
            topics.USBL_GEOMETRY.fqn,
            serialize_message(cv.build_geometry(scn.array, "semi_spherical_17")),
            t0_ns,
        )
        for k in range(round(seconds / dt)):
            t = t0_ns + (k + 1) * 10_000_000
            stamp = k * dt
            p, q, v_r, omega = x[0:3], x[3:7], x[7:10], x[10:13]
            R = rot_from_quat(q)
            v = v_r + R.T @ truth.v_c_I
            if k % 10 == 0:
                tdoa = measure_tdoa(x, truth, 0.0, 0.0)
                w.write(topics.USBL_TDOA.fqn, serialize_message(cv.build_tdoa(tdoa)), t + 1_000)
                now = (t + 1_000) * 1e-9
                timing.hold_ping(HeldPing(timing.tdoa_stamp(now), tdoa, now, now))
                w.write(
                    topics.DVL_VELOCITY.fqn, serialize_message(cv.build_twist(v, stamp, frames)), t + 2_000
                )
                sup.on_dvl_ground(stamp, v, np.zeros((3, 3)), received=(t + 2_000) * 1e-9)
                w.write(
                    topics.DVL_WATER_VELOCITY.fqn,
                    serialize_message(cv.build_twist(v_r, stamp, frames)),
                    t + 3_000,
                )
                sup.on_dvl_water(stamp, v_r, np.zeros((3, 3)), received=(t + 3_000) * 1e-9)
                odom = cv.build_odometry(p, q, v, omega, stamp, frames)
                w.write(topics.SIM_GROUND_TRUTH.fqn, serialize_message(odom), t + 3_500)
            w.write(topics.AHRS_IMU.fqn, serialize_message(cv.build_imu(q, omega, stamp, frames)), t + 4_000)
            now = (t + 4_000) * 1e-9
            sup.on_ahrs(stamp, q, omega, received=now)
            held = timing.take_ping()
            if held is not None:
                sup.on_tdoa(held.stamp, held.value, received=held.received, clock=held.clock)
            timing.commanded(now)
            tau, _, out = sup.command(now)
            assert out is not None, sup.reason  # every input fresh: the law's command
            wrench = cv.build_wrench(tau[0], tau[1], tau[2], stamp, frames)
            w.write(topics.CONTROLLER_WRENCH.fqn, serialize_message(wrench), t + 6_000, t + 5_000)
            d = out.d.copy()
            wrenches.append(
                {"inputs": law.inputs, "tau": tau.copy(), "z2": float(out.z2), "d": d, "stamp": stamp}
            )
            x = rk4_step(x, tau, dt, truth.v_c_I, scn.vehicle)
    return wrenches
