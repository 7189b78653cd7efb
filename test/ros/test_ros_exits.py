"""Every way out of a live controller process commands zero first; bad parameter files are one line.

The probe subscribes to controller/wrench with a reliable reader, as a thruster allocator would:
the node waits for reliable readers to acknowledge its last samples before it exits.

The controller is homing (non-zero wrench) when each exit starts: a stop request (SIGINT, SIGTERM),
an exception in a callback, a lifecycle shutdown; a refused configuration at start publishes the zero
too (a restarted controller that refuses must not leave the thrusters on the previous command).
"""

from __future__ import annotations

import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from geometry_msgs.msg import WrenchStamped
from lifecycle_msgs.srv import ChangeState
from ros_processes import CONFIG, Collector, NodeProcess, ProcessLauncher, RosProbe, ros_args
from std_msgs.msg import String

from auv_homing_ros.interfaces import conversions as conv
from auv_homing_ros.interfaces import topics

pytestmark = pytest.mark.ros

HERE = Path(__file__).parent
SENSORS = str(HERE / "sensor_publisher.py")
BASE = {"require_geometry": False, "use_sim_time": False}


def _tau(msg: WrenchStamped) -> np.ndarray:
    return conv.parse_wrench(msg, conv.FrameConvention.NED_FRD).tau


def _homing(launcher: ProcessLauncher, probe: RosProbe, wrench: Collector[WrenchStamped]) -> None:
    launcher.start_command([sys.executable, SENSORS], name="sensors").wait_for_line("publishing", 60.0)
    assert probe.spin_until(lambda: bool(wrench.messages) and np.any(_tau(wrench.messages[-1]) != 0.0), 30.0)


def _ends_with_zero(probe: RosProbe, wrench: Collector[WrenchStamped], proc: NodeProcess) -> None:
    """The process has exited; once its last messages are in, the last wrench is zero."""
    probe.spin_for(0.5)
    assert wrench.messages, proc.output
    assert not np.any(_tau(wrench.messages[-1])), (_tau(wrench.messages[-1]), proc.output[-2000:])


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_while_homing_ends_with_a_zero_wrench(
    launcher: ProcessLauncher, probe: RosProbe, sig: signal.Signals
) -> None:
    wrench = probe.subscribe(topics.CONTROLLER_WRENCH, qos=topics.RELIABLE_QOS)
    proc = launcher.start("controller", params_file=CONFIG / "controller.yaml", params=BASE)
    proc.wait_for_line("fingerprint", 60.0)
    _homing(launcher, probe, wrench)
    proc.proc.send_signal(sig)
    assert proc.wait_exit(timeout=10.0) == 0, proc.output
    _ends_with_zero(probe, wrench, proc)


def test_an_exception_in_a_callback_ends_with_a_zero_wrench(
    launcher: ProcessLauncher, probe: RosProbe
) -> None:
    wrench = probe.subscribe(topics.CONTROLLER_WRENCH, qos=topics.RELIABLE_QOS)
    proc = launcher.start_command(
        [sys.executable, str(HERE / "raising_controller.py"), *ros_args(CONFIG / "controller.yaml", BASE)],
        name="raising_controller",
    )
    proc.wait_for_line("fingerprint", 60.0)
    _homing(launcher, probe, wrench)
    pub = probe.publisher(String, "test/raise")
    pub.publish(String(data="now"))
    assert proc.wait_exit(timeout=10.0) == 1, proc.output
    assert "injected failure: now" in proc.output
    _ends_with_zero(probe, wrench, proc)


def test_a_lifecycle_shutdown_ends_with_a_zero_wrench(launcher: ProcessLauncher, probe: RosProbe) -> None:
    wrench = probe.subscribe(topics.CONTROLLER_WRENCH, qos=topics.RELIABLE_QOS)
    state = probe.subscribe(topics.CONTROLLER_STATE)
    proc = launcher.start("controller", params_file=CONFIG / "controller.yaml", params=BASE)
    proc.wait_for_line("fingerprint", 60.0)
    _homing(launcher, probe, wrench)
    client = probe.node.create_client(ChangeState, "/controller/change_state")
    assert probe.spin_until(client.service_is_ready, 20.0)
    request = ChangeState.Request()
    request.transition.label = "shutdown"
    future = client.call_async(request)
    assert probe.spin_until(future.done, 20.0) and future.result().success
    assert proc.wait_exit(timeout=10.0) == 0, proc.output
    _ends_with_zero(probe, wrench, proc)
    state.wait_for(lambda m: m.data == "finalized", what="'finalized'")


def test_a_refused_configuration_publishes_a_zero_wrench(launcher: ProcessLauncher, probe: RosProbe) -> None:
    # A reliable reader, as a thruster allocator would use: the node waits for its acknowledgement
    # (a best-effort reader that is still discovering the new writer can miss it).
    wrench = probe.subscribe(topics.CONTROLLER_WRENCH, qos=topics.RELIABLE_QOS)
    proc = launcher.start(
        "controller",
        params_file=CONFIG / "controller.yaml",
        params={**BASE, "vehicle": "/no/such/vehicle.yaml"},
    )
    assert proc.wait_exit(timeout=30.0) == 2, proc.output
    assert "'vehicle'" in proc.wait_for_line("FATAL", timeout=5.0)
    _ends_with_zero(probe, wrench, proc)


NODES = ("controller", "usbl_driver", "simulator", "recorder", "player")


@pytest.mark.parametrize("node", NODES)
@pytest.mark.parametrize("problem", ["missing", "yaml_syntax"])
def test_a_bad_parameter_file_is_one_line_and_exit_2(
    launcher: ProcessLauncher, tmp_path: Path, node: str, problem: str
) -> None:
    path = tmp_path / f"{node}.yaml"
    if problem == "yaml_syntax":
        path.write_text(f"/**/{node}:\n  ros__parameters:\n    rate: [1.0, 2.0\n")
    extra = [str(tmp_path / "none.mcap")] if node == "player" else []
    proc = launcher.start(node, params_file=path, extra_args=extra)
    assert proc.wait_exit(timeout=60.0) == 2, proc.output
    lines = [line for line in proc.output.splitlines() if line.strip()]
    assert len(lines) == 1, proc.output
    assert str(path) in lines[0] and "Traceback" not in proc.output
    assert ("cannot read" if problem == "missing" else "not valid YAML at line 4") in lines[0], lines[0]


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_while_the_entry_point_imports_is_a_stop_request(sig: signal.Signals) -> None:
    """The console script's module notes a signal from its first statements on, before it imports
    the stop handling and the node: the process exits 0 with no traceback and names the signal."""
    code = (
        "import os, sys\n"
        "from auv_homing_ros.ros import entry, stop\n"
        f"os.kill(os.getpid(), {int(sig)})\n"  # before the entry point installs the stop handlers
        "status = entry.controller()\n"
        "print('stop by', stop.received())\n"
        "sys.exit(status)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert "Traceback" not in out.stderr + out.stdout, out.stderr
    assert out.stdout.strip() == f"stop by {sig.name}", out.stdout
