"""``auv-homing sil``: the three nodes in the loop, against the core simulation."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from ros_processes import CONFIG, NodeProcess, ProcessLauncher, RosProbe, venv_executable

from auv_homing_ros.interfaces import conversions as conv
from auv_homing_ros.interfaces import topics

pytestmark = [pytest.mark.ros, pytest.mark.slow]


def _json_line(proc: NodeProcess) -> dict[str, object]:
    line = next(line for line in reversed(proc.lines) if line.startswith("{"))
    return dict(json.loads(line))


def _node_pids(proc: NodeProcess) -> dict[str, int]:
    line = proc.wait_for_line(r"sil: ROS_DOMAIN_ID=\d+; started", timeout=60.0)
    return {name: int(pid) for name, pid in re.findall(r"(\w+) \(pid (\d+)\)", line)}


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    return True


def _domain() -> str:
    return os.environ["ROS_DOMAIN_ID"]


def _core_summary(*args: str) -> dict[str, object]:
    """``auv-homing simulate paper_section6 --json ARGS`` (the core simulation): its JSON summary."""
    core = subprocess.run(
        [sys.executable, "-m", "auv_homing_ros.cli", "simulate", "paper_section6", "--json", *args],
        capture_output=True,
        text=True,
        check=True,
    )
    return dict(json.loads(core.stdout.strip().splitlines()[-1]))


def test_paper_scenario_arrives_like_the_core_simulation(launcher: ProcessLauncher) -> None:
    expected = _core_summary()
    sil = launcher.start_command(["auv-homing", "sil", "paper_section6", "--json"], name="sil")
    pids = _node_pids(sil)
    assert set(pids) == {"simulator", "usbl_driver", "controller"}
    assert sil.wait_exit(timeout=1500.0) == 0, sil.output
    summary = _json_line(sil)
    assert summary["arrived"] is True
    assert float(summary["cpa_m"]) <= 1.0  # type: ignore[arg-type]
    t_sil, t_core = float(summary["t_arrival_s"]), float(expected["t_arrival_s"])  # type: ignore[arg-type]
    assert abs(t_sil - t_core) <= 0.02 * t_core, (t_sil, t_core)
    assert summary["late_commands"] == 0
    assert float(summary["realtime_factor"]) > 1.0  # type: ignore[arg-type]
    assert summary["resolved"] == expected["resolved"]
    assert not [name for name, pid in pids.items() if _alive(pid)], "node processes left after sil returned"


def test_pipelined_sil_arrives_like_the_core_simulation(launcher: ProcessLauncher) -> None:
    # A pinger about 100 m away (arrival after about 106 s): one step of command delay must not move
    # the arrival time by more than the 2 %.
    near = ["--set", "scenario.target_position=[100.0,40.0,60.0]"]
    expected = _core_summary(*near)
    sil = launcher.start_command(
        ["auv-homing", "sil", "paper_section6", "--json", "--pipeline", *near], name="sil_pipeline"
    )
    assert sil.wait_exit(timeout=900.0) == 0, sil.output
    summary = _json_line(sil)
    assert summary["pipeline"] is True and summary["lockstep"] is True
    assert summary["arrived"] is True and summary["late_commands"] == 0, summary
    t_sil, t_core = float(summary["t_arrival_s"]), float(expected["t_arrival_s"])  # type: ignore[arg-type]
    assert abs(t_sil - t_core) <= 0.02 * t_core, (t_sil, t_core)


def test_pipeline_needs_lockstep(launcher: ProcessLauncher) -> None:
    sil = launcher.start_command(
        ["auv-homing", "sil", "paper_section6", "--pipeline", "--no-lockstep", "--rate", "5"], name="sil_bad"
    )
    assert sil.wait_exit(timeout=60.0) == 2, sil.output
    assert "--pipeline is a lockstep mode" in sil.output


def test_lockstep_simulator_refuses_to_start_without_the_drivers_answers(launcher: ProcessLauncher) -> None:
    """A usbl_driver without ``answer_inputs`` cannot serve a lockstep simulator: the simulator says
    so within its start_timeout and exits non-zero instead of running a race."""
    sim_time = {"use_sim_time": True}
    launcher.start("usbl_driver", CONFIG / "usbl_driver.yaml", params=sim_time)
    launcher.start("controller", CONFIG / "controller.yaml", params=sim_time)
    simulator = launcher.start("simulator", CONFIG / "simulator.yaml", params={"start_timeout": 15.0})
    assert simulator.wait_exit(timeout=90.0) != 0, simulator.output
    assert "usbl/handled: 0 of 1 publisher(s) matched (a usbl_driver with answer_inputs: true)" in (
        simulator.output
    ), simulator.output


def _sil_trajectory(launcher: ProcessLauncher, probe: RosProbe, frames: str) -> dict[int, np.ndarray]:
    """Run 60 s of the paper scenario in ``frames``; ground-truth positions (NED) by stamp [ns]."""
    truth = probe.subscribe(topics.SIM_GROUND_TRUTH)
    sil = launcher.start_command(
        [
            "auv-homing", "sil", "paper_section6", "--json", "--frames", frames,
            "--set", "scenario.duration=60.0", "--domain-id", _domain(), "--start-delay", "2.0",
        ],
        name=f"sil_{frames}",
    )  # fmt: skip
    while sil.alive():
        probe.spin_until(lambda: not sil.alive(), 1.0)
    assert sil.wait_exit(timeout=10.0) == 0, sil.output
    probe.spin_for(0.5)  # drain what is still queued for us
    convention = conv.FrameConvention(frames)
    out = {}
    for m in truth.messages:
        assert m.header.frame_id == ("world_ned" if frames == "ned_frd" else "world_enu")
        s = conv.parse_odometry(m, convention)
        out[round(s.stamp * 1e9)] = np.concatenate([s.p, s.v])
    probe.node.destroy_subscription(truth.sub)
    return out


def test_enu_flu_gives_the_same_trajectory_as_ned_frd(launcher: ProcessLauncher, probe: RosProbe) -> None:
    ned = _sil_trajectory(launcher, probe, "ned_frd")
    enu = _sil_trajectory(launcher, probe, "enu_flu")
    common = sorted(set(ned) & set(enu))
    assert len(common) > 500, (len(ned), len(enu))  # 10 Hz over 60 s, allowing a few lost samples
    a = np.array([ned[k] for k in common])
    b = np.array([enu[k] for k in common])
    # The vehicle did move (and turn: the pinger is not straight ahead): over ground at least
    # V_d - |v_c| = 1 m/s. (Samples the probe lost shorten the span: a fixed 100 m failed on CI with 98.8 m.)
    span_s = (common[-1] - common[0]) * 1e-9
    moved = np.linalg.norm(a[-1, :3] - a[0, :3])
    assert span_s > 40.0 and moved > 1.0 * span_s, (span_s, moved)
    np.testing.assert_allclose(b[:, :3], a[:, :3], atol=0.05)  # [m] positions, back in NED
    np.testing.assert_allclose(b[:, 3:], a[:, 3:], atol=1e-3)  # [m/s] body velocities, back in FRD


def test_no_node_left_after_sigint(launcher: ProcessLauncher, probe: RosProbe) -> None:
    truth = probe.subscribe(topics.SIM_GROUND_TRUTH)
    sil = launcher.start_command(
        ["auv-homing", "sil", "paper_section6", "--domain-id", _domain()], name="sil_interrupted"
    )
    pids = _node_pids(sil)
    truth.wait(3, timeout=120.0)  # the loop is running
    assert all(_alive(pid) for pid in pids.values())
    sil.proc.send_signal(signal.SIGINT)
    assert sil.wait_exit(timeout=60.0) == 130, sil.output
    assert "interrupted" in sil.output
    assert not [name for name, pid in pids.items() if _alive(pid)], "node processes left after Ctrl-C"


def test_a_runner_started_with_sigint_ignored_still_stops_on_it(launcher: ProcessLauncher) -> None:
    """A script's ``auv-homing sil ... &`` inherits SIGINT ignored; SIGINT to its pid still stops the run."""
    sil = launcher.start_command(
        ["/bin/sh", "-c", f"trap '' INT; exec {venv_executable('auv-homing')} sil paper_section6 "
         f"--domain-id {_domain()}"],
        name="sil_sigint_ignored",
    )  # fmt: skip
    pids = _node_pids(sil)
    sil.wait_for_line(r"sil: t = .* controller homing", timeout=120.0)  # the loop is running
    sil.proc.send_signal(signal.SIGINT)
    assert sil.wait_exit(timeout=60.0) == 130, sil.output
    assert not [name for name, pid in pids.items() if _alive(pid)], "node processes left after SIGINT"


def test_record_writes_an_mcap_file(launcher: ProcessLauncher, tmp_path: Path) -> None:
    out = tmp_path / "run.mcap"
    sil = launcher.start_command(
        [
            "auv-homing",
            "sil",
            "paper_section6",
            "--json",
            "--set",
            "scenario.duration=5.0",
            "--record",
            str(out),
        ],
        name="sil_record",
    )
    assert sil.wait_exit(timeout=300.0) == 0, sil.output
    assert _json_line(sil)["record"] == str(out)
    data = out.read_bytes()
    assert data.startswith(b"\x89MCAP0\r\n") and data.endswith(b"\x89MCAP0\r\n")  # a complete file
    assert topics.CONTROLLER_WRENCH.name.encode() in data and topics.AHRS_IMU.name.encode() in data
