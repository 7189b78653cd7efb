"""simulator: the stepped plant of ``simulation/`` in place of the vehicle (software in the loop).

The node steps :class:`~auv_homing_ros.simulation.plant.SteppedPlant` (eq. 10 with the scenario's
constant current, RK4, ``sim.dt``; the one sensor schedule and fault model of ``simulation/``) and
publishes what is due at each step: ``dvl/velocity`` and ``dvl/water_velocity``, the USBL's
output (and ``usbl/range`` with ``publish_range``), ``ahrs/imu``, ``sim/ground_truth`` and ``/clock``.
It applies the latest ``controller/wrench`` (τ_u, τ_q, τ_r) over each step.

Sensors. The USBL is the scenario's ``usbl.device``: ``arrivals`` on ``usbl/arrivals`` (stamped with
the ping time), a commercial USBL's Evologics ``USBLANGLES`` sentence (``angles``) or ``FIX`` line
(``position``) on ``usbl/lines``, each ``usbl.fix_latency`` after its ping. The DVL and the AHRS
(and the USBL transceiver's axes) are simulated mounted as the ``*_frame_id``, ``*_mount_rpy_deg``
and ``dvl_lever_arm`` parameters say (the controller's names: give both nodes the same values), and
published in their frames.

Timing. The node runs on wall time itself and publishes simulation time on ``/clock``; the other
nodes run with ``use_sim_time``. ``rate`` is the real-time factor: simulation seconds per wall
second (0: as fast as the loop goes). With ``lockstep`` (the default) each AHRS sample waits for the
wrench computed from it (matched by stamp, at most ``lockstep_timeout`` wall seconds), so the loop
is the core simulation's — command from the sample at t_k, held over [t_k, t_k + dt] — at whatever
speed the processes allow. In lockstep each USBL output also waits for the driver's answer, one
``usbl/handled`` per input, accepted or refused, sent after the driver's outputs of it (driver
parameter ``answer_inputs``; ``msg_docs/usbl_handled.md``), at most ``lockstep_timeout``, else it
counts in ``late_pings``. That happens before the AHRS sample goes out: the controller then gets
every step's inputs in one order, DVL, ping, AHRS, and on one clock, so a run is reproducible
(``auv-homing rerun``). With ``pipeline`` as well, the step [t_k, t_k + dt] integrates with the
command of the previous sample while the controller computes the command of the sample at t_k, so
the two processes work at the same time: one integration step (``sim.dt``) of command delay. The
next step's messages wait for that command (the first step waits for its own), so the controller
never holds two steps' inputs at once.

Scenario. Parameter ``scenario`` (a name or a file) with the ``--set``-style overrides of
``scenario_set`` (``auv-homing sil`` passes its own ``--set`` items there).

Start and end. Before t = 0 the node publishes nothing but ``/diagnostics``: it waits (at most
``start_timeout``) until ``controller/state`` says the controller is ready (anything but
``waiting``: usbl/geometry verified), every subscriber of its topics and every publisher of its
subscriptions (in lockstep ``controller/wrench`` and ``usbl/handled``) is matched, with
``start_wait_node`` until that node subscribes to ``start_wait_topics``, then ``start_delay`` more
(the far end of a match may lag this node's). Step 0 then publishes ``/clock`` = 0, the t = 0 samples
once and the ping a run starts from (the core loops take it before the first step; it is
delivered at once, without ``usbl.fix_latency``). The node stops
when the USBL array centre is within the scenario's arrival radius of the pinger, or at the time
limit; it announces the end on ``/diagnostics`` (stamped with sim time, as the other nodes' reports
are in SIL) and in the log, writes the JSON summary to ``summary_file`` (same keys as ``auv-homing
simulate --json`` plus timing), and exits when ``exit_on_end`` is true.

Faults: the scenario's ``faults`` section (:mod:`auv_homing_ros.simulation.faults`). During
``stop_ahrs`` no sample is published; in lockstep each skipped sample waits at most
``fault_wait`` wall seconds for a watchdog wrench instead of its own. The summary lists the
controller states seen (``controller_states``, in order of change: every change, also those sent
while this process was stopped).

Stalls (:mod:`auv_homing_ros.ros.sim_watch`): wall-clock gaps of at least ``stall_gap`` between two
steps (the simulator stopped: ``/clock`` stopped) and stretches of late commands as long (the
controller or the driver stopped) are logged and listed in the summary (``stalls``). With
``progress_file`` the node writes its progress (sim time, real-time factor, controller state,
states seen, stalls) as JSON every ``progress_period`` wall seconds.
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from geometry_msgs.msg import WrenchStamped
from rclpy.executors import Executor
from rclpy.node import Node
from std_msgs.msg import Empty, String

from auv_homing_ros.devices.usbl_lines import format_fix_line, format_usblangles_line
from auv_homing_ros.errors import ConfigError
from auv_homing_ros.interfaces import conversions as conv
from auv_homing_ros.interfaces import topics
from auv_homing_ros.ros.input_order import AfterEarlierInputs
from auv_homing_ros.ros.params import (
    DiagnosticsReporter,
    StatusReport,
    declare_parameters,
    parameter_error,
    steady_clock,
)
from auv_homing_ros.ros.process import run_node, spin_once, spin_until_stopped
from auv_homing_ros.ros.sim_watch import StallWatch, write_json
from auv_homing_ros.ros.stop import SPIN_PERIOD
from auv_homing_ros.settings.scenario import load_scenario
from auv_homing_ros.simulation.plant import SteppedPlant, UsblFix, json_safe

__all__ = ["SimulatorNode", "main"]


def _ns(t: float) -> int:
    """Simulation time in integer nanoseconds, as the stamp of a message carries it."""
    return round(t * 1e9)


class SimulatorNode(Node):
    """The simulator node (see the module docstring); :meth:`run` is its main loop."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("simulator", **kwargs)
        self.params = declare_parameters(self)
        p = self.params
        if self.get_parameter("use_sim_time").value:
            raise parameter_error(
                self, "use_sim_time", "the simulator publishes /clock and must run on wall time"
            )
        if not p["lockstep"] and p["rate"] <= 0.0:
            raise parameter_error(self, "rate", "0 (as fast as possible) needs lockstep: true")
        try:
            scn = load_scenario(p["scenario"], p["scenario_set"])
        except ConfigError as exc:
            raise parameter_error(self, "scenario", exc) from exc
        dt = scn.get("sim.dt")
        self.frames = conv.Frames.create(p["frame_convention"], p["world_frame_id"], p["body_frame_id"])
        self.mounts = mounts = conv.sensor_mounts(p.values, self.frames)
        self.plant = plant = SteppedPlant(
            scn, truth_every=max(1, round(1.0 / (p["ground_truth_rate"] * dt))), mounts=mounts
        )
        self._clock_every = max(1, round(float(p["clock_period"]) / dt))
        self._lockstep = bool(p["lockstep"])
        self._pipeline = self._lockstep and bool(p["pipeline"])
        self._tau = np.zeros(3)
        self._tau_stamp_ns: int | None = None
        self._taus: dict[int, np.ndarray] = {}  # pipeline: wrenches by the stamp [ns] they answer
        self._wrenches = 0
        self._wrenches_at_start = 0
        self._state_before_run = ""
        self._controller_state = ""
        self._states_seen: list[str] = []
        self._late = 0
        self._late_pings = 0
        self._inputs_sent = 0  # lockstep: USBL inputs published, and the driver's usbl/handled answers
        self._inputs_handled = 0
        self._phase = "waiting for the controller"
        self._watch = StallWatch(float(p["stall_gap"]))
        self._wall_start: float | None = None
        self._wall_end: float | None = None
        self.summary: dict[str, Any] | None = None

        self._clock_pub = topics.CLOCK.create_publisher(self)
        self._imu_pub = topics.AHRS_IMU.create_publisher(self)
        self._dvl_pub = topics.DVL_VELOCITY.create_publisher(self)
        self._water_pub = topics.DVL_WATER_VELOCITY.create_publisher(self)
        self._arrivals_pub = topics.USBL_ARRIVALS.create_publisher(self)
        self._lines_pub = topics.USBL_LINES.create_publisher(self)
        self._range_pub = topics.USBL_RANGE.create_publisher(self) if p["publish_range"] else None
        self._truth_pub = topics.SIM_GROUND_TRUTH.create_publisher(self)
        # each wrench after the state word the controller sent before it (input_order)
        wrench_in = AfterEarlierInputs(self, self._on_wrench, str(p["executor"]))
        self._wrench_sub = topics.CONTROLLER_WRENCH.create_subscription(self, wrench_in)
        # Every change: two states sent while this process was stopped arrive together on resume.
        self._state_sub = topics.CONTROLLER_STATE.create_subscription(self, self._on_state, depth=100)
        self._handled_sub = topics.USBL_HANDLED.create_subscription(self, self._on_handled)
        # /diagnostics on sim time, as the nodes with use_sim_time stamp theirs: one clock per run.
        self._diagnostics = DiagnosticsReporter(
            self, self._report, p["diagnostics_period"], stamp=lambda: self.plant.t
        )
        if p["progress_file"]:
            self.create_timer(float(p["progress_period"]), self._write_progress, clock=steady_clock())
        plant.warm_up()  # a cold numba cache would stall the first step for seconds (a controller stall)
        sch = plant.schedule
        self.get_logger().info(
            f"scenario {scn.source}: dt {dt:g} s, AHRS every {sch.ahrs_every}, DVL every {sch.dvl_every}, "
            f"ping every {sch.ping_every} steps ({plant.device}, latency {plant.latency_steps} steps), "
            f"limit {scn.get('scenario.duration'):g} s; "
            f"rate {p['rate']:g}x, lockstep {p['lockstep']}, frames {self.frames.convention.value}"
        )

    # ---------------------------------------------------------------------------------------------
    # Subscriptions

    def _on_wrench(self, msg: WrenchStamped) -> None:
        tau = conv.parse_wrench(msg, self.frames.convention).tau
        if np.all(np.isfinite(tau)):
            self._wrenches += 1
            first_two = self._phase == "running" and self._wrenches - self._wrenches_at_start == 2
            if first_two and not self._states_seen:
                self._states_seen.append(self._state_before_run)  # the first command kept the state
            self._tau_stamp_ns = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
            if self._pipeline:  # applied by stamp, one step later (_apply_pipelined)
                self._taus[self._tau_stamp_ns] = tau
            else:
                self._tau = tau

    def _on_handled(self, msg: Empty) -> None:
        self._inputs_handled += 1

    def _on_state(self, msg: String) -> None:
        self._controller_state = conv.parse_state(msg)
        if self._phase != "running":
            return
        # The run's states, from its first command on. The controller sends its state after the wrench
        # of a command that changed it (and again with each report), and the two reach this node in
        # that order: a word before the run's first wrench is the state before the run; a new word
        # between the first and the second is the first command's. The state before the run between
        # them may be a report sent before the first wrench that arrived after it (two topics): the
        # second wrench then takes it as the first command's, if no other word came (_on_wrench).
        word, seen, n = self._controller_state, self._states_seen, self._wrenches - self._wrenches_at_start
        if n == 0:
            self._state_before_run = word
        elif (n == 1 and not seen and word != self._state_before_run) or (seen and seen[-1] != word):
            seen.append(word)

    # ---------------------------------------------------------------------------------------------
    # Publishing the plant's samples

    def _publish_dvl(self, stamp: float, faults: bool = True) -> None:
        s = self.plant.dvl(faults)
        frame = self.mounts.dvl.frame_id
        if s.v is not None:
            self._dvl_pub.publish(
                conv.build_twist(s.v, stamp, self.frames, linear_covariance=s.covariance, frame_id=frame)
            )
        self._water_pub.publish(
            conv.build_twist(s.v_r, stamp, self.frames, linear_covariance=s.covariance, frame_id=frame)
        )

    def _publish_fix(self, fix: UsblFix) -> None:
        """Publish the USBL output of one ping, stamped with the ping (its range with ``publish_range``)."""
        if fix.arrivals is not None:
            self._arrivals_pub.publish(conv.build_arrivals(fix.arrivals, fix.stamp))
        else:
            if fix.position is not None:
                line = format_fix_line(fix.stamp, fix.position)
            else:
                line = format_usblangles_line(fix.stamp, self.plant.t, fix.bearing, fix.elevation)
            self._lines_pub.publish(conv.build_lines(line))
        if self._range_pub is not None:
            self._range_pub.publish(conv.build_range(fix.range_m, fix.stamp, self.frames))

    def _publish_imu(self, stamp: float, faults: bool = True) -> bool:
        """Publish the AHRS sample; False when there is none (``stop_ahrs``)."""
        s = self.plant.imu(faults)
        if s is None:
            return False
        self._imu_pub.publish(
            conv.build_imu(
                s.q,
                s.omega,
                stamp,
                self.frames,
                angular_velocity_covariance=s.rate_covariance,
                frame_id=self.mounts.ahrs.frame_id,
            )
        )
        return True

    def _publish_ground_truth(self) -> None:
        p, q, v, omega = self.plant.ground_truth()
        self._truth_pub.publish(conv.build_odometry(p, q, v, omega, self.plant.t, self.frames))

    # ---------------------------------------------------------------------------------------------
    # Main loop

    def _spin_until(self, executor: Executor, done: Callable[[], bool], deadline: float) -> bool:
        running = self._phase == "running"
        if running:
            self._watch.beat(self.plant.t, time.monotonic())
        while not done():
            left = deadline - time.monotonic()
            if left <= 0.0:
                return False
            spin_once(executor, left)
            if running:
                self._watch.beat(self.plant.t, time.monotonic(), min(left, SPIN_PERIOD))
        return True

    def _unmatched(self) -> list[str]:
        """What the start still waits for, as far as this node can see: endpoints not matched yet."""
        out = []
        needed = [
            (self._clock_pub, 1),
            (self._imu_pub, 1),
            (self._dvl_pub, 1),
            (self._water_pub, 1),
            (self._arrivals_pub, int(self.plant.device == "arrivals")),
            (self._lines_pub, int(self.plant.device != "arrivals")),
            (self._truth_pub, 0),
            *([(self._range_pub, 0)] if self._range_pub is not None else []),
        ]
        for pub, least in needed:
            want = max(least, self.count_subscribers(pub.topic_name))
            if pub.get_subscription_count() < want:
                out.append(
                    f"{pub.topic_name}: {pub.get_subscription_count()} of {want} subscriber(s) matched"
                )
        subs = [(self._state_sub, 1)]
        if self._lockstep:
            subs += [(self._wrench_sub, 1), (self._handled_sub, 1)]
        for sub, least in subs:
            want = max(least, self.count_publishers(sub.topic_name))
            if sub.get_publisher_count() < want:
                hint = " (a usbl_driver with answer_inputs: true)" if sub is self._handled_sub else ""
                matched = sub.get_publisher_count()
                out.append(f"{sub.topic_name}: {matched} of {want} publisher(s) matched{hint}")
        if not self._controller_state:
            out.append("controller/state: nothing received")
        elif self._controller_state == "waiting":
            out.append("controller/state: waiting (for usbl/geometry)")
        name = str(self.params["start_wait_node"])
        out += [f"{topic}: not subscribed by {name!r}" for topic in self._not_yet_subscribed()]
        return out

    def _wait_for_start(self, executor: Executor) -> None:
        """Publish nothing until everything is matched, then ``start_delay`` more (see the module doc)."""
        deadline = time.monotonic() + float(self.params["start_timeout"])
        ready_since: float | None = None
        while True:
            missing = self._unmatched()
            now = time.monotonic()
            if missing:
                ready_since = None
            elif ready_since is None:
                ready_since = now
            elif now - ready_since >= float(self.params["start_delay"]):
                break
            if now > deadline:
                raise ConfigError(
                    f"not ready to start within start_timeout = {self.params['start_timeout']:g} s: "
                    + "; ".join(missing)
                    + "; are a controller and a usbl_driver running on this ROS domain with the same array?"
                )
            spin_once(executor, 0.02)  # a stop request leaves the wait too
        self.get_logger().info(f"controller is {self._controller_state}: starting the simulation")

    def _apply_pipelined(self, executor: Executor, stamp: int | None) -> None:
        """Pipeline: take the wrench answering the AHRS sample stamped ``stamp`` [ns] as τ of this step.

        Waits for it at most ``lockstep_timeout`` (then keeps the held τ, counted late); ``None`` (no
        sample in the previous step, during ``stop_ahrs``): the latest wrench received (a watchdog's).
        Wrenches up to that stamp are then dropped.
        """
        if stamp is None:
            if not self._taus:
                return
            stamp = max(self._taus)
        else:
            want = stamp
            timeout = time.monotonic() + float(self.params["lockstep_timeout"])
            if not self._spin_until(executor, lambda: want in self._taus, timeout):
                self._late += 1
        self._tau = self._taus.get(stamp, self._tau)
        for old in [s for s in self._taus if s <= stamp]:
            del self._taus[old]

    def _not_yet_subscribed(self) -> list[str]:
        """Topics of ``start_wait_topics`` with a publisher but no ``start_wait_node`` subscription yet."""
        name = str(self.params["start_wait_node"])
        if not name:
            return []
        ns = self.get_namespace()
        missing = []
        for wanted in self.params["start_wait_topics"] or topics.DEFAULT_RECORD_TOPICS:
            topic = self.resolve_topic_name(str(wanted))
            if self.count_publishers(topic) == 0:
                continue
            subs = self.get_subscriptions_info_by_topic(topic)
            if not any(i.node_name == name and i.node_namespace == ns for i in subs):
                missing.append(topic)
        return missing

    def _publish_step_usbl(self, executor: Executor, fixes: list[UsblFix]) -> None:
        """Publish the USBL outputs of this step; in lockstep each waits for the driver's answer.

        The answer is one ``usbl/handled`` per input (``msg_docs/usbl_handled.md``), at most
        ``lockstep_timeout``; else the ping counts as late and the inputs not answered yet are
        forgotten, so that an input the driver never read costs one timeout, not one per later ping.
        """
        for fix in fixes:
            self._publish_fix(fix)
            if not self._lockstep:
                continue
            self._inputs_sent += 1
            timeout = time.monotonic() + float(self.params["lockstep_timeout"])
            if not self._spin_until(executor, lambda: self._inputs_handled >= self._inputs_sent, timeout):
                self._late_pings += 1
                self._inputs_sent = self._inputs_handled

    def _command_of_step(self, executor: Executor, t: float, first: bool) -> int | None:
        """Publish the AHRS sample at ``t`` [s] and (lockstep) wait for its wrench τ.

        Returns the pipeline's pending stamp [ns]: the sample whose wrench the next step applies (None
        when no sample went out). The first step of a pipelined run waits for its own wrench.
        """
        self._tau_stamp_ns = None  # the answer is a wrench received after this sample
        if not self._publish_imu(t):  # stop_ahrs: wait at most fault_wait for a watchdog wrench
            n = self._wrenches
            wait = float(self.params["fault_wait"]) if self._lockstep else 0.0
            self._spin_until(executor, lambda: self._wrenches > n, time.monotonic() + wait)
            return None
        if self._pipeline:
            if not first:
                return _ns(t)
            self._apply_pipelined(executor, _ns(t))
        elif self._lockstep:
            stamp = _ns(t)
            timeout = time.monotonic() + float(self.params["lockstep_timeout"])
            if not self._spin_until(executor, lambda: self._tau_stamp_ns == stamp, timeout):
                self._late += 1
        return None

    def run(self, executor: Executor) -> None:
        """Wait for the controller, simulate until arrival or the time limit, announce the end."""
        self._wait_for_start(executor)
        plant = self.plant
        first_ping = plant.measure()  # the ping a run starts from, drawn before step 0 as the core loops do
        self._phase = "running"
        self._states_seen = []
        self._wrenches_at_start = self._wrenches
        self._state_before_run = self._controller_state
        self._wall_start = wall0 = time.monotonic()
        pending: int | None = None  # pipeline: stamp [ns] of the sample whose wrench this step applies
        while True:
            t, due = plant.t, plant.due()
            late = self._late
            if self._pipeline and plant.k > 0:  # before this step's messages reach the controller
                self._apply_pipelined(executor, pending)
                pending = None
            if plant.k % self._clock_every == 0:
                self._clock_pub.publish(conv.build_clock(t))
            if due.dvl:
                self._publish_dvl(t)
            self._publish_step_usbl(executor, [first_ping] if plant.k == 0 else plant.usbl(due.ping))
            if due.ahrs:
                pending = self._command_of_step(executor, t, first=plant.k == 0)
            plant.track()
            if due.truth:
                self._publish_ground_truth()
            if plant.at_end():
                break
            rate = float(self.params["rate"])
            if rate > 0.0:
                self._spin_until(executor, lambda: False, wall0 + (t + plant.cfg.dt) / rate)
            elif not self._lockstep:
                spin_once(executor, 0.0)
            self._watch_step(t, self._late > late)
            plant.advance(self._tau)
        self._wall_end = time.monotonic()
        self._watch.finish(self._wall_end)
        self._publish_ground_truth()
        self._finish()
        if not self.params["exit_on_end"]:
            spin_until_stopped(executor)

    def _watch_step(self, t: float, late: bool) -> None:
        n = len(self._watch.stalls)
        self._watch.beat(t, time.monotonic())
        self._watch.step(t, time.monotonic(), late)
        for stall in self._watch.stalls[n:]:
            self.get_logger().error(
                f"stall at t = {stall.t_s:.2f} s: {stall.wall_s:.2f} s wall "
                + (
                    "without a step (the simulator was stopped)"
                    if stall.kind == "clock"
                    else f"of late commands ({stall.late_commands})"
                )
            )

    def _progress(self) -> dict[str, Any]:
        t = self.plant.t
        wall = (
            (self._wall_end or time.monotonic()) - self._wall_start if self._wall_start is not None else 0.0
        )
        return {
            "phase": self._phase,
            "t_s": t,
            "duration_s": float(self.plant.scenario.get("scenario.duration")),
            "wall_s": wall,
            "realtime_factor": t / wall if wall > 0 else 0.0,
            "controller_state": self._controller_state,
            "controller_states": self._states_seen,
            "late_commands": self._late,
            "stalls": [s.as_dict() for s in self._watch.stalls],
        }

    def _write_progress(self) -> None:
        write_json(str(self.params["progress_file"]), json_safe(self._progress()))

    def _finish(self) -> None:
        assert self._wall_start is not None and self._wall_end is not None
        plant = self.plant
        wall = self._wall_end - self._wall_start
        t_end = plant.t
        self.summary = summary = {
            **plant.summary(),
            "sim_wall_time_s": wall,
            "sim_realtime_factor": t_end / wall if wall > 0 else math.inf,
            "late_commands": self._late,
            "late_pings": self._late_pings,
            "lockstep": self._lockstep,
            "pipeline": self._pipeline,
            "frame_convention": self.frames.convention.value,
            "controller_states": self._states_seen or [self._controller_state],
            "stalls": [s.as_dict() for s in self._watch.stalls],
            "longest_step_gap_s": self._watch.longest_gap_s,
        }
        self._phase = "arrived" if plant.arrived else "time limit"
        self.get_logger().info(
            (
                f"ARRIVED at t = {plant.t_arrival:.2f} s"
                if plant.arrived
                else f"TIME LIMIT at t = {t_end:.2f} s"
            )
            + f"; closest approach {plant.cpa:.3f} m at t = {plant.t_cpa:.2f} s; {wall:.1f} s wall "
            f"({summary['sim_realtime_factor']:.1f}x real time), {self._late} late command(s), "
            f"{self._late_pings} late ping(s)"
        )
        self._diagnostics.publish()
        path = str(self.params["summary_file"])
        if path:
            write_json(path, json_safe(summary))
        if self.params["progress_file"]:
            self._write_progress()

    def _report(self) -> Sequence[StatusReport]:
        plant = self.plant
        t = plant.t
        wall = (
            (self._wall_end or time.monotonic()) - self._wall_start if self._wall_start is not None else 0.0
        )
        values: dict[str, object] = {
            "phase": self._phase,
            "t": t,
            "range_m": plant.range_m,
            "cpa_m": plant.cpa,
            "late_commands": self._late,
            "late_pings": self._late_pings,
            "controller_state": self._controller_state,
            "realtime_factor": t / wall if wall > 0 else 0.0,
            "rate": float(self.params["rate"]),
            "scenario": plant.scenario.source,
        }
        level = conv.DiagnosticLevel.WARN if self._late or self._late_pings else conv.DiagnosticLevel.OK
        if self._phase == "arrived":
            message = f"arrived at t = {plant.t_arrival:.2f} s"
        elif self._phase == "time limit":
            level, message = conv.DiagnosticLevel.WARN, f"time limit at t = {t:.2f} s without arrival"
        else:
            message = f"{self._phase}, t = {t:.2f} s"
        if self._late:
            message += f"; {self._late} command(s) late"
        if self._late_pings:
            message += f"; {self._late_pings} ping(s) late"
        return [StatusReport(level, "run", message, values)]


def main(args: Sequence[str] | None = None) -> int:
    """Entry point of the ``simulator`` executable."""
    return run_node(SimulatorNode, args, spin=lambda node, executor: node.run(executor))


if __name__ == "__main__":
    sys.exit(main())
