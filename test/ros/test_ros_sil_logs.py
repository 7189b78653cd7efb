"""A fresh ``auv-homing sil --record`` log: any ROS tool reads it, and ``rerun`` reproduces the controller."""

from __future__ import annotations

import json
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from ros_processes import ProcessLauncher
from rosbags.highlevel import AnyReader
from std_msgs.msg import String
from test_ros_sil_inputs import COMMERCIAL_USBL, MOUNTING

from auv_homing_ros.core.control import HomingController
from auv_homing_ros.interfaces import conversions as conv
from auv_homing_ros.interfaces import topics
from auv_homing_ros.log.reader import LogReader
from auv_homing_ros.log.rerun import RerunResult, rerun
from auv_homing_ros.log.writer import McapLogWriter
from auv_homing_ros.settings.scenario import load_scenario
from auv_homing_ros.simulation.plant import SteppedPlant
from auv_homing_ros.supervision.supervisor import Supervisor, SupervisorParams

pytestmark = [pytest.mark.ros, pytest.mark.slow]

#: The paper scenario cut to 20 s of sim time (2001 AHRS samples, a ping every step).
SETTINGS = ("--set", "scenario.duration=20.0")


def _record(launcher: ProcessLauncher, path: Path, *options: str) -> dict[str, Any]:
    """Run ``auv-homing sil paper_section6 --record PATH`` with ``options``; its JSON summary."""
    sil = launcher.start_command(
        ["auv-homing", "sil", "paper_section6", "--json", *SETTINGS, "--record", str(path), *options],
        name=f"sil_{path.stem}",
    )
    assert sil.wait_exit(timeout=900.0) == 0, sil.output
    line = next(line for line in reversed(sil.lines) if line.startswith("{"))
    summary: dict[str, Any] = json.loads(line)
    assert summary["late_commands"] == 0 and summary["late_pings"] == 0, summary
    return summary


@pytest.fixture(scope="module")
def lockstep_log(module_launcher: ProcessLauncher, tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("sil_logs") / "lockstep.mcap"
    _record(module_launcher, path)
    return path


@pytest.fixture(scope="module")
def pipelined_arrivals_log(
    module_launcher: ProcessLauncher, tmp_path_factory: pytest.TempPathFactory
) -> Path:
    path = tmp_path_factory.mktemp("sil_logs") / "pipelined_arrivals.mcap"
    summary = _record(module_launcher, path, "--pipeline", "--record-arrivals")
    assert summary["pipeline"] is True
    return path


@pytest.fixture(scope="module")
def direction_mounted_log(module_launcher: ProcessLauncher, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Pings from a commercial USBL's fixes (``usbl/direction``), a DVL and an AHRS in frames of their
    own, mounted rotated (and the DVL aft), declared to both nodes."""
    path = tmp_path_factory.mktemp("sil_logs") / "direction_mounted.mcap"
    sets = [a for s in COMMERCIAL_USBL for a in ("--set", s)]
    params = [f"--param={node}.{k}={v}" for node in ("simulator", "controller") for k, v in MOUNTING.items()]
    _record(module_launcher, path, *sets, *params)
    return path


def _read_with_rosbags(
    path: Path,
) -> tuple[Counter[str], Counter[tuple[str, bytes]], list[tuple[str, float]], int]:
    """Every message through rosbags: per-topic counts, counts of each (topic, serialized message) at
    the first log time, the header (and /clock) stamps [s], and the first log time [ns]."""
    counts: Counter[str] = Counter()
    at_start: Counter[tuple[str, bytes]] = Counter()
    stamps: list[tuple[str, float]] = []
    start: int | None = None
    with AnyReader([path]) as reader:
        for connection, log_ns, raw in reader.messages():
            msg = reader.deserialize(raw, connection.msgtype)
            start = log_ns if start is None else start
            counts[connection.topic] += 1
            if log_ns == start:
                at_start[(connection.topic, bytes(raw))] += 1
            header = getattr(msg, "header", None)
            if header is not None:
                stamps.append((connection.topic, header.stamp.sec + 1e-9 * header.stamp.nanosec))
            if connection.topic == topics.CLOCK.name:
                stamps.append((connection.topic, msg.clock.sec + 1e-9 * msg.clock.nanosec))
    assert start is not None
    return counts, at_start, stamps, start


@pytest.mark.parametrize("which", ["lockstep_log", "pipelined_arrivals_log"])
def test_any_ros_reader_decodes_every_message_of_a_sil_log(
    which: str, request: pytest.FixtureRequest
) -> None:
    path: Path = request.getfixturevalue(which)
    counts, at_start, stamps, _ = _read_with_rosbags(path)
    with LogReader(path) as log:
        summary = {t.topic: t.count for t in log.info().topics}
    assert dict(counts) == {t: n for t, n in summary.items() if n}  # rosbags decoded every message
    # (After the run the controller's stall watchdog may add zero wrenches until the runner stops it.)
    assert counts[topics.AHRS_IMU.fqn] == 2001 and counts[topics.CONTROLLER_WRENCH.fqn] >= 2001
    negative = [(t, s) for t, s in stamps if s < 0.0]
    assert not negative, negative[:5]
    # At most one message per topic at t = 0 (the old handshake sent each sensor sample there 1,317
    # times; the state held before the first /clock and the first command's state both had t = 0).
    per_topic = Counter(t for (t, _), n in at_start.items() for _ in range(n))
    crowded = {t: n for t, n in per_topic.items() if n > 1}
    assert not crowded, f"more than one message of a topic at the first log time: {crowded}"
    assert per_topic[topics.AHRS_IMU.fqn] == 1 and per_topic[topics.USBL_GEOMETRY.fqn] == 1
    if which == "pipelined_arrivals_log":
        assert topics.USBL_TDOA.fqn not in summary and counts[topics.USBL_ARRIVALS.fqn] == 2001


def test_every_node_stamps_diagnostics_with_sim_time(lockstep_log: Path) -> None:
    by_node: dict[str, list[float]] = {}
    with LogReader(lockstep_log) as log:
        decode = log.decoder_for(topics.DIAGNOSTICS.name)
        for raw in log.iter_raw([topics.DIAGNOSTICS.name]):
            msg = decode(raw.data)
            node = msg.status[0].name.split(":")[0]
            by_node.setdefault(node, []).append(msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec)
    assert set(by_node) == {"simulator", "usbl_driver", "controller"}
    for node, stamps in by_node.items():  # wall-clock stamps would be about 1.7e9 s
        assert min(stamps) >= 0.0 and max(stamps) <= 20.0, (node, min(stamps), max(stamps))


def _assert_identity(result: RerunResult, path: Path) -> None:
    """Every command paired and equal; logged wrenches left over are the stall watchdog's after the end
    and the controller's zero on its way out."""
    with LogReader(path) as log:
        logged = next(t.count for t in log.info().topics if t.topic == topics.CONTROLLER_WRENCH.fqn)
    assert result.clock.startswith("/clock")
    assert result.t_s.shape[0] == 2001 and result.skipped == 0 and result.extra == 0
    assert result.t_s.shape[0] + result.stalled + result.exit_zero == logged
    for axis in result.axes:
        assert axis.max_rel <= 1e-9, (axis, result.explanation)
    assert not result.explanation
    assert np.abs(result.logged).max(axis=0).min() > 0  # every axis was exercised


def test_rerun_reproduces_a_lockstep_sil_run(lockstep_log: Path) -> None:
    result = rerun(lockstep_log, overrides=[SETTINGS[1]], rel_tol=1e-9)
    assert result.tdoa_source == topics.USBL_TDOA.name
    _assert_identity(result, lockstep_log)
    # The TDOAs rebuilt from the logged arrivals by the ping check are those the driver published.
    rebuilt = rerun(lockstep_log, overrides=[SETTINGS[1]], rel_tol=1e-9, tdoa_from_arrivals=True)
    assert rebuilt.tdoa_source.startswith(topics.USBL_ARRIVALS.name)
    _assert_identity(rebuilt, lockstep_log)
    np.testing.assert_array_equal(rebuilt.recomputed, result.recomputed)


def test_rerun_reproduces_a_pipelined_sil_run_recorded_with_arrivals(pipelined_arrivals_log: Path) -> None:
    result = rerun(pipelined_arrivals_log, overrides=[SETTINGS[1]], rel_tol=1e-9)
    assert result.tdoa_source == f"{topics.USBL_ARRIVALS.name} (2001 rebuilt)"
    _assert_identity(result, pipelined_arrivals_log)


def test_rerun_reproduces_a_sil_run_of_the_direction_source_with_mounted_sensors(
    direction_mounted_log: Path,
) -> None:
    """The re-run takes the run's settings: the scenario's (``--set``) and the controller's node-only
    parameters (the mounting, as ``sil --param controller.*`` gave them); without the mounting the
    frame check refuses the DVL and AHRS samples and the commands differ."""
    overrides = [SETTINGS[1], *COMMERCIAL_USBL]
    mounting = {k: json.loads(v) if v.startswith("[") else v for k, v in MOUNTING.items()}
    result = rerun(direction_mounted_log, overrides=overrides, params=mounting, rel_tol=1e-9)
    assert result.tdoa_source == topics.USBL_DIRECTION.name
    _assert_identity(result, direction_mounted_log)
    undeclared = rerun(direction_mounted_log, overrides=overrides, rel_tol=1e-9)
    assert undeclared.explanation and any(a.first_divergence_s is not None for a in undeclared.axes)


def test_sil_feeds_the_law_what_the_supervised_core_loop_does(lockstep_log: Path) -> None:
    """The plant and supervisor stepped without ROS, as the core's supervised run steps them: the
    ping a run starts from, then per step the DVL, the ping and the AHRS sample before the command.
    Every SIL wrench equals that loop's command (the driver's Δ_eq fitted again by the controller
    differs from the fit of the arrivals in the last bits only)."""
    scn = load_scenario("paper_section6", [SETTINGS[1]])
    plant = SteppedPlant(scn)
    sup = Supervisor(
        scn.array,
        HomingController(scn.array.model, scn.vehicle, scn.gains),
        SupervisorParams(scn.settings(*SupervisorParams.GROUPS)),
    )
    sup.on_arrivals(0.0, plant.arrivals())
    core = []
    while True:
        t, due = plant.t, plant.due()
        if due.dvl:
            dvl = plant.dvl()
            sup.on_dvl(t, dvl.v, dvl.v_r, dvl.covariance, dvl.covariance)
        if due.ping and (arrivals := plant.ping()) is not None:
            sup.on_arrivals(t, arrivals)
        imu = plant.imu()
        assert due.ahrs and imu is not None
        sup.on_ahrs(t, imu.q, imu.omega)
        tau, _, _ = sup.command(t)
        core.append(tau)
        plant.track()
        if plant.at_end():
            break
        plant.advance(tau)
    with LogReader(lockstep_log) as log:
        decode = log.decoder_for(topics.CONTROLLER_WRENCH.fqn)
        sil = {}
        for raw in log.iter_raw([topics.CONTROLLER_WRENCH.fqn]):
            w = decode(raw.data)
            k = round((w.header.stamp.sec * 1_000_000_000 + w.header.stamp.nanosec) / 10_000_000)
            # the first of a stamp: the answer to that AHRS sample (the stall watchdog's come after the end)
            sil.setdefault(k, np.array([w.wrench.force.x, w.wrench.torque.y, w.wrench.torque.z]))
    assert sorted(sil) == list(range(len(core)))
    logged, expected = np.array([sil[k] for k in range(len(core))]), np.array(core)
    scale = np.abs(expected).max(axis=0)
    assert np.all(scale > 0)
    assert np.max(np.abs(logged - expected) / scale) <= 1e-9


def test_rerun_names_the_input_the_controller_did_not_have(lockstep_log: Path, tmp_path: Path) -> None:
    """A copy of the log with one more usbl/tdoa (pinger dead ahead) just before the AHRS sample of
    t = 5 s: the logged wrench was computed without it, and the report says so."""
    copy = tmp_path / "extra_tdoa.mcap"
    with LogReader(lockstep_log) as log:
        types = log.topic_types()
        extra_sent: int | None = None
        with McapLogWriter(copy) as out:
            for topic, type_name in types.items():
                out.add_topic(topic, type_name)
            for raw in log.iter_raw():
                if raw.topic == topics.AHRS_IMU.fqn and raw.log_time_ns == 5_000_000_000:
                    extra_sent = raw.publish_time_ns - 1
                    # Stamped just after the step's own ping (a later ping; the same stamp is a duplicate).
                    ahead = conv.build_tdoa(log_array_tdoa(log), stamp=5.0001)
                    out.write(topics.USBL_TDOA.fqn, serialize_message(ahead), raw.log_time_ns, extra_sent)
                out.write(raw.topic, raw.data, raw.log_time_ns, raw.publish_time_ns, raw.sequence)
    assert extra_sent is not None
    result = rerun(copy, overrides=[SETTINGS[1]], rel_tol=1e-9)
    first = result.axes[2].first_divergence_s  # tau_r: it turns for the pinger ahead
    assert first is not None and 5.0 <= first <= 5.02, first  # the wrench's log time: a step late at most
    text = "\n".join(result.explanation)
    assert "first difference: the wrench stamped 5.000 s" in text
    assert "explained: without tdoa stamped 5.000 s at sim time 5.000 s" in text, text


def log_array_tdoa(log: LogReader) -> np.ndarray:
    """Δ of a plane wave from straight ahead for the logged array (usbl/geometry)."""
    raw = next(iter(log.iter_raw([topics.USBL_GEOMETRY.fqn])))
    info = conv.parse_geometry(deserialize_message(raw.data, String))
    return np.asarray(info.array.tdoa_from_direction(np.array([1.0, 0.0, 0.0])))
