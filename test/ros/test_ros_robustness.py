"""The controller node against bad, stale and vanishing inputs (issue 5), as a live process."""

from __future__ import annotations

import signal
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from ros_processes import CONFIG, Collector, NodeProcess, ProcessLauncher, RosProbe
from std_msgs.msg import String

from auv_homing_ros.interfaces import conversions as conv
from auv_homing_ros.interfaces import topics
from auv_homing_ros.settings.scenario import load_scenario

pytestmark = pytest.mark.ros

NED = conv.Frames.create("ned_frd")
AHRS_TIMEOUT = 0.2
WATCHDOG = 0.05
#: Scheduling slack of a loaded test machine on top of "timeout + one period" [s].
SLACK = 0.25


def _tau(msg: WrenchStamped) -> np.ndarray:
    return conv.parse_wrench(msg, conv.FrameConvention.NED_FRD).tau


def _statuses(msg: DiagnosticArray) -> dict[str, conv.DiagnosticSample]:
    return {s.name: s for s in conv.parse_diagnostic_array(msg)}


class _Feed:
    """In-test publishers of a consistent input set (pinger ahead-right-below, cruising at V_d)."""

    def __init__(self, probe: RosProbe) -> None:
        self.probe = probe
        self.array = load_scenario("paper_section6").array
        d = np.array([0.8, 0.36, 0.48])
        self.good_tdoa = self.array.tdoa_from_direction(d / np.linalg.norm(d))
        self.tdoa = probe.advertise(topics.USBL_TDOA)
        self.dvl = probe.advertise(topics.DVL_VELOCITY)
        self.water = probe.advertise(topics.DVL_WATER_VELOCITY)
        self.imu = probe.advertise(topics.AHRS_IMU)
        self.t = 0.0
        self.ahrs_sent = time.monotonic()

    def run(
        self,
        until: Callable[[], bool],
        timeout: float,
        ahrs: bool = True,
        ground: bool = True,
        tdoa: np.ndarray | None = None,
        send_tdoa: bool = True,
    ) -> bool:
        """Publish every 10 ms until ``until()`` holds (True) or ``timeout`` wall seconds (False)."""
        deadline = time.monotonic() + timeout
        v_r = np.array([2.0, 0.0, 0.0])
        while time.monotonic() < deadline:
            self.t += 0.01
            if send_tdoa:
                self.tdoa.publish(conv.build_tdoa(self.good_tdoa if tdoa is None else tdoa))
            if ground:
                self.dvl.publish(conv.build_twist(v_r + np.array([0.0, -1.0, 0.0]), self.t, NED))
            self.water.publish(conv.build_twist(v_r, self.t, NED))
            if ahrs:
                self.imu.publish(conv.build_imu(np.array([1.0, 0.0, 0.0, 0.0]), np.zeros(3), self.t, NED))
                self.ahrs_sent = time.monotonic()
            if self.probe.spin_until(until, 0.01):
                return True
        return until()


def _controller(launcher: ProcessLauncher, **params: object) -> NodeProcess:
    base: dict[str, object] = {
        "require_geometry": False,
        "use_sim_time": False,
        "diagnostics_period": 0.2,
        "ahrs_timeout": AHRS_TIMEOUT,
        "watchdog_period": WATCHDOG,
    }
    proc = launcher.start("controller", params_file=CONFIG / "controller.yaml", params={**base, **params})
    proc.wait_for_line(r"fingerprint", timeout=60.0)
    return proc


def _is_homing(wrench: Collector[WrenchStamped], state: Collector[String]) -> bool:
    """The last state is ``homing`` and the last wrench is not zero."""
    return (
        bool(state.messages)
        and state.messages[-1].data == "homing"
        and bool(wrench.messages)
        and bool(np.any(_tau(wrench.messages[-1]) != 0.0))
    )


def _homing(feed: _Feed, wrench: Collector[WrenchStamped], state: Collector[String]) -> None:
    assert feed.run(
        lambda: _is_homing(wrench, state),
        timeout=30.0,
    ), "the controller did not start homing"


def test_ahrs_stop_gives_zero_wrench_safe_and_error_then_recovers(
    launcher: ProcessLauncher, probe: RosProbe
) -> None:
    wrench = probe.subscribe(topics.CONTROLLER_WRENCH)
    state = probe.subscribe(topics.CONTROLLER_STATE)
    diag = probe.subscribe(topics.DIAGNOSTICS)
    proc = _controller(launcher)
    feed = _Feed(probe)
    _homing(feed, wrench, state)

    n0 = len(wrench.messages)
    assert feed.run(
        lambda: any(not np.any(_tau(m)) for m in wrench.messages[n0:]), timeout=5.0, ahrs=False
    ), "no zero wrench after the AHRS stopped"
    i_zero = next(i for i in range(n0, len(wrench.messages)) if not np.any(_tau(wrench.messages[i])))
    delay = wrench.stamps[i_zero] - feed.ahrs_sent
    assert delay <= AHRS_TIMEOUT + WATCHDOG + SLACK, delay
    assert feed.run(lambda: state.messages[-1].data == "safe", timeout=5.0, ahrs=False)

    def ahrs_error(m: DiagnosticArray) -> bool:
        s = _statuses(m)
        home, ahrs = s.get("controller: homing"), s.get("controller: ahrs")
        return (
            home is not None
            and ahrs is not None
            and home.level is conv.DiagnosticLevel.ERROR
            and "ahrs stale" in home.message
            and ahrs.level is conv.DiagnosticLevel.ERROR
        )

    assert feed.run(lambda: any(ahrs_error(m) for m in diag.messages), timeout=5.0, ahrs=False)
    n1 = len(wrench.messages)
    assert feed.run(lambda: len(wrench.messages) >= n1 + 3, timeout=5.0, ahrs=False)
    assert all(not np.any(_tau(m)) for m in wrench.messages[i_zero:]), "a command while AHRS is stale"

    _homing(feed, wrench, state)  # AHRS back: homing again by itself
    assert proc.stop() == 0, proc.output


@pytest.mark.parametrize(
    ("label", "make", "reason"),
    [
        ("nan", lambda good: np.where(np.arange(good.size) == 3, np.nan, good), "non_finite"),
        ("short", lambda good: good[:-1], "wrong_length"),
        ("over_baseline", lambda good: np.where(np.arange(good.size) == 0, 1e-2, good), "exceeds_baseline"),
    ],
)
def test_bad_tdoa_array_is_rejected_counted_and_warned(
    launcher: ProcessLauncher,
    probe: RosProbe,
    label: str,
    make: Callable[[np.ndarray], np.ndarray],
    reason: str,
) -> None:
    wrench = probe.subscribe(topics.CONTROLLER_WRENCH)
    state = probe.subscribe(topics.CONTROLLER_STATE)
    diag = probe.subscribe(topics.DIAGNOSTICS)
    proc = _controller(launcher)
    feed = _Feed(probe)
    _homing(feed, wrench, state)
    bad = make(feed.good_tdoa.copy())

    def warned(m: DiagnosticArray) -> bool:
        s = _statuses(m).get("controller: tdoa")
        return (
            s is not None
            and s.level is conv.DiagnosticLevel.WARN
            and reason in s.message
            and int(s.values.get(f"rejected_{reason}", "0")) >= 5
        )

    n0 = len(wrench.messages)
    assert feed.run(lambda: any(warned(m) for m in diag.messages), timeout=2.5, tdoa=bad), label
    # Rejected whole: the last good direction is still used (within tdoa_timeout), commands finite.
    assert all(np.all(np.isfinite(_tau(m))) for m in wrench.messages[n0:])
    assert state.messages[-1].data == "homing"
    assert proc.stop() == 0, proc.output


def test_bottom_lock_loss_degrades_then_falls_back_to_section_iv(
    launcher: ProcessLauncher, probe: RosProbe
) -> None:
    wrench = probe.subscribe(topics.CONTROLLER_WRENCH)
    state = probe.subscribe(topics.CONTROLLER_STATE)
    diag = probe.subscribe(topics.DIAGNOSTICS)
    proc = _controller(launcher, dvl_ground_timeout=0.3, current_hold_timeout=1.5)
    feed = _Feed(probe)
    _homing(feed, wrench, state)

    def homing_status(m: DiagnosticArray, text: str) -> bool:
        s = _statuses(m).get("controller: homing")
        return s is not None and s.level is conv.DiagnosticLevel.WARN and text in s.message

    assert feed.run(
        lambda: any(homing_status(m, "filtered estimate") for m in diag.messages), timeout=10.0, ground=False
    ), "no WARN naming the filtered current estimate after bottom lock loss"
    assert state.messages[-1].data == "degraded"
    assert feed.run(
        lambda: any(homing_status(m, "Section IV") for m in diag.messages), timeout=10.0, ground=False
    ), "no fallback to the Section IV law after current_hold_timeout"
    assert state.messages[-1].data == "degraded"
    assert np.any(_tau(wrench.messages[-1]) != 0.0), "degraded must keep homing"
    ground = _statuses(diag.messages[-1])["controller: dvl_ground"]
    assert ground.level is conv.DiagnosticLevel.WARN and "bottom lock lost" in ground.message
    assert proc.stop() == 0, proc.output


@pytest.mark.parametrize("sim_time", [False, True], ids=["steady_clock", "sim_time"])
def test_sigkill_of_the_sensor_source_zeroes_the_output(
    launcher: ProcessLauncher, probe: RosProbe, sim_time: bool
) -> None:
    wrench = probe.subscribe(topics.CONTROLLER_WRENCH)
    state = probe.subscribe(topics.CONTROLLER_STATE)
    stall = 0.5
    proc = _controller(launcher, use_sim_time=sim_time, stall_timeout=stall)
    source = launcher.start_command(
        [sys.executable, str(Path(__file__).with_name("sensor_publisher.py"))]
        + (["--clock"] if sim_time else []),
        name="sensor_publisher",
    )
    source.wait_for_line("publishing", timeout=60.0)
    assert probe.spin_until(
        lambda: _is_homing(wrench, state),
        timeout=30.0,
    ), "the controller did not home on the sensor source"
    source.proc.send_signal(signal.SIGKILL)
    source.wait_exit(timeout=10.0)
    killed = time.monotonic()
    limit = (stall if sim_time else AHRS_TIMEOUT) + WATCHDOG + SLACK
    n0 = len(wrench.messages)
    assert probe.spin_until(lambda: any(not np.any(_tau(m)) for m in wrench.messages[n0:]), timeout=5.0), (
        "no zero wrench after the sensor source died"
    )
    i_zero = next(i for i in range(n0, len(wrench.messages)) if not np.any(_tau(wrench.messages[i])))
    assert wrench.stamps[i_zero] - killed <= limit
    assert probe.spin_until(lambda: state.messages[-1].data == "safe", timeout=5.0)
    assert proc.stop() == 0, proc.output


def test_sigkill_of_the_simulator_node_gives_safe_within_the_stall_timeout(
    launcher: ProcessLauncher, probe: RosProbe
) -> None:
    """The real simulator (it also owns /clock) dies mid-run: sim time stops, so only the controller's
    wall-clock stall timeout can notice; the wrench is zero within it and the state is safe."""
    wrench = probe.subscribe(topics.CONTROLLER_WRENCH)
    state = probe.subscribe(topics.CONTROLLER_STATE)
    stall = 0.5
    launcher.start(
        "usbl_driver",
        params_file=CONFIG / "usbl_driver.yaml",
        params={"use_sim_time": True, "answer_inputs": True},
    )
    controller = launcher.start(
        "controller",
        params_file=CONFIG / "controller.yaml",
        params={"use_sim_time": True, "stall_timeout": stall, "watchdog_period": WATCHDOG},
    )
    simulator = launcher.start("simulator", params_file=CONFIG / "simulator.yaml", params={"rate": 1.0})
    simulator.wait_for_line("starting the simulation", timeout=90.0)
    assert probe.spin_until(lambda: _is_homing(wrench, state), timeout=30.0), (
        controller.output + simulator.output
    )
    simulator.proc.send_signal(signal.SIGKILL)
    assert simulator.wait_exit(timeout=10.0) == -signal.SIGKILL
    killed = time.monotonic()
    n0 = len(wrench.messages)
    assert probe.spin_until(lambda: any(not np.any(_tau(m)) for m in wrench.messages[n0:]), timeout=5.0), (
        "no zero wrench after the simulator died"
    )
    i_zero = next(i for i in range(n0, len(wrench.messages)) if not np.any(_tau(wrench.messages[i])))
    assert wrench.stamps[i_zero] - killed <= stall + WATCHDOG + SLACK
    assert probe.spin_until(lambda: state.messages[-1].data == "safe", timeout=5.0)
    assert controller.stop() == 0, controller.output


def test_sigterm_of_every_node_exits_cleanly(launcher: ProcessLauncher, probe: RosProbe) -> None:
    state = probe.subscribe(topics.CONTROLLER_STATE)
    driver = launcher.start(
        "usbl_driver",
        params_file=CONFIG / "usbl_driver.yaml",
        params={"use_sim_time": True, "answer_inputs": True},
    )
    controller = launcher.start(
        "controller", params_file=CONFIG / "controller.yaml", params={"use_sim_time": True}
    )
    simulator = launcher.start(
        "simulator", params_file=CONFIG / "simulator.yaml", params={"rate": 1.0, "exit_on_end": True}
    )
    # The loop is closed once the simulator has driven the controller to 'homing'.
    assert probe.spin_until(lambda: any(m.data == "homing" for m in state.messages), timeout=90.0), (
        controller.output + simulator.output
    )
    simulator.wait_for_line("starting the simulation", timeout=30.0)
    for proc in (simulator, controller, driver):
        proc.proc.send_signal(signal.SIGTERM)
        assert proc.wait_exit(timeout=20.0) == 0, proc.output
