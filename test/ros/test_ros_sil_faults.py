"""SIL with the scenario's ``faults`` section, arrival by overflight, and a node dying mid-run."""

from __future__ import annotations

import json
import os
import re
import signal

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from ros_processes import NodeProcess, ProcessLauncher, RosProbe

from auv_homing_ros.ros import conversions as conv

pytestmark = [pytest.mark.ros, pytest.mark.slow]

#: A pinger about 100 m away: the paper scenario's core simulation arrives after about 106 s.
NEAR = "scenario.target_position=[100.0,40.0,60.0]"


def _summary(proc: NodeProcess) -> dict[str, object]:
    line = next(line for line in reversed(proc.lines) if line.startswith("{"))
    return dict(json.loads(line))


def _sil(launcher: ProcessLauncher, name: str, *sets: str) -> dict[str, object]:
    argv = ["auv-homing", "sil", "paper_section6", "--json", "--domain-id", os.environ["ROS_DOMAIN_ID"]]
    for s in (NEAR, *sets):
        argv += ["--set", s]
    proc = launcher.start_command(argv, name=name)
    assert proc.wait_exit(timeout=900.0) == 0, proc.output
    return _summary(proc)


def test_stop_ahrs_gives_safe_then_recovers_and_arrives(launcher: ProcessLauncher) -> None:
    summary = _sil(launcher, "sil_stop_ahrs", "faults.stop_ahrs=[10.0,12.0]", "scenario.duration=300.0")
    states = summary["controller_states"]
    assert isinstance(states, list)
    assert "safe" in states, states
    assert "homing" in states[states.index("safe") + 1 :], f"no recovery after safe: {states}"
    assert summary["arrived"] is True, summary
    assert float(summary["cpa_m"]) <= 1.0  # type: ignore[arg-type]


@pytest.mark.parametrize(("how", "extra"), [("overflight", []), ("range", ["--range"])])
def test_vehicle_stops_near_the_pinger_instead_of_circling(
    launcher: ProcessLauncher, probe: RosProbe, how: str, extra: list[str]
) -> None:
    # An arrival radius the vehicle cannot reach: the simulator does not stop it at the pinger (closest
    # approach about 1 m at t ≈ 106 s), so only the controller ends the homing — by overflight (pinger
    # behind for overflight_time) or, with usbl/range, by range ≤ arrival_radius; the run goes on to
    # t = 125 s.
    diag = probe.collect(DiagnosticArray, "/diagnostics")
    argv = [
        "auv-homing",
        "sil",
        "paper_section6",
        "--json",
        "--domain-id",
        os.environ["ROS_DOMAIN_ID"],
        *extra,
    ]
    for s in (NEAR, "scenario.arrival_radius=0.001", "scenario.duration=125.0"):
        argv += ["--set", s]
    sil = launcher.start_command(argv, name=f"sil_{how}")
    assert probe.spin_until(lambda: not sil.alive(), 900.0), "sil did not end"
    assert sil.wait_exit(timeout=10.0) == 0, sil.output
    summary = _summary(sil)
    states = summary["controller_states"]
    assert isinstance(states, list) and states[-1] == "arrived", states
    assert summary["arrived"] is False  # the simulator's radius was never reached ...
    assert float(summary["cpa_m"]) <= 2.0  # type: ignore[arg-type]
    # ... but with zero thrust after arrival the vehicle coasts to a stop and drifts with the 1 m/s
    # current (11 m, 16 m in these runs) instead of turning back at 2 m/s and circling the pinger.
    assert float(summary["range_end_m"]) <= 25.0, summary  # type: ignore[arg-type]
    reasons = [
        st.message
        for m in diag.messages
        for st in conv.parse_diagnostic_array(m)
        if st.name == "controller: arrival" and st.message.startswith("arrived")
    ]
    assert reasons and all(f"arrived: {how}" in r for r in reasons), reasons


def test_runner_reports_a_dead_node_and_stops_the_rest(launcher: ProcessLauncher) -> None:
    argv = ["auv-homing", "sil", "paper_section6", "--domain-id", os.environ["ROS_DOMAIN_ID"]]
    sil = launcher.start_command(argv, name="sil_node_dies")
    line = sil.wait_for_line(r"sil: ROS_DOMAIN_ID=\d+; started", timeout=60.0)
    pids = {name: int(pid) for name, pid in re.findall(r"(\w+) \(pid (\d+)\)", line)}
    os.kill(pids["controller"], signal.SIGKILL)
    code = sil.wait_exit(timeout=120.0)
    assert code != 0
    assert re.search(r"controller exited with status -9", sil.output), sil.output
    left = []
    for name, pid in pids.items():
        try:
            os.kill(pid, 0)
            left.append(name)
        except ProcessLookupError:
            pass
    assert not left, f"node processes left after the runner gave up: {left}"
