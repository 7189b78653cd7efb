"""controller: one :class:`~auv_homing_ros.supervision.supervisor.Supervisor` → ``controller/wrench``.

The node is ROS plumbing: parameters → :class:`SupervisorParams` and the law, each message →
one conversion (:mod:`auv_homing_ros.interfaces.conversions`) → one ``sup.on_*`` call, and
``sup.command(now)`` → the wrench and the state. Validation, timeouts, the states (``waiting``,
``homing``, ``degraded``, ``safe``, ``arrived``, ``disabled``), between-pings rotation and arrival are
the supervisor's (its module docstring is the reference; ``msg_docs/controller_state.md``).

Inputs (sensor-data QoS): the ping source of ``direction_source``: ``usbl/tdoa`` (Δ, paper pair
order, with the ping's stamp in its padding; a message without one is stamped with the node's ROS
clock at reception, made strictly increasing) or ``usbl/direction`` (a stamped unit direction in
``usbl_frame_id``; the other source's messages are ignored), ``dvl/velocity`` (v over ground),
``dvl/water_velocity`` (v_r through water), ``ahrs/imu`` (attitude, ω), optional ``usbl/range``
(range array centre → pinger [m]). A ping is held and checked at the next AHRS sample (after it)
or command, the newest one if several came in between (``tdoa_superseded`` /
``direction_superseded`` on ``/diagnostics``; :mod:`~auv_homing_ros.supervision.feed`), so a flood
costs one check per command. ``usbl/geometry`` (latched) from the driver: the node waits (state
``waiting``, τ = 0) until it has checked it and refuses to start (exit status 2) when the first one
differs from its own array; a differing or unreadable one later (a second publisher, a restarted
driver) gives ``safe`` (τ = 0 at once, ERROR on ``/diagnostics``) with the verified array kept,
until a matching one arrives. Each sensor's ``frame_id`` must be its ``*_frame_id`` (default: the
body frame id); its mounting (``*_mount_rpy_deg``, ``*_lever_arm``, the tf transform body → sensor
in the node's frame convention) is compensated by the supervisor; a message in another frame is
rejected, counted on ``/diagnostics`` (``rejected_wrong_frame``) and warned about, throttled.

Clocks. The supervisor's ``received``/``now`` are the steady clock in real operation and the node
clock (sim time from ``/clock``) under ``use_sim_time``; stamps are the messages' header stamps,
checked against the receipt time on the node's ROS clock (the supervisor's stamp rule: future
stamps rejected, backward clock jumps re-synchronised; each refusal and jump is warned about at most
once per ``warn_period``).

Output. On every AHRS sample (or every ``1/control_rate`` seconds of AHRS stamps) one
``controller/wrench`` (force.x = τ_u [N], torque.y = τ_q [N m], torque.z = τ_r [N m], body frame)
stamped with the AHRS stamp. A watchdog also commands when no command was made for
``watchdog_period`` (stamped with the ROS clock), so a stale AHRS still gives τ = 0 within
``ahrs_timeout`` + ``watchdog_period``: a steady-clock timer in real operation; under
``use_sim_time`` a check on sim time at every input message, and a steady-clock stall check: no
AHRS message for ``stall_timeout`` wall seconds (the simulator or ``/clock`` stopped) tells the
supervisor it is stalled (``safe``). ``controller/state`` (latched word) on every change and with
each ``/diagnostics`` report; ``/diagnostics``: the supervisor's entries with the node's values.
Service ``~/enable`` (std_srvs/SetBool) enables and disables homing (re-enabling clears an arrival).

Input order (:mod:`auv_homing_ros.ros.input_order`). Under the wait-set executor an AHRS sample is
handled (``sup.on_ahrs``, then the command) after every input that reached the node before it
(``/clock``, the ping, DVL). In lockstep SIL the step's ping reaches the node before its AHRS
sample (the simulator sends the sample after the driver's ``usbl/handled``, which follows the
driver's outputs), so each command has its step's ping and a recorded run re-runs exactly.

Sampled-data bound (K·T < 2, ``core/sampling.py``). The node cannot know its sensors' rates before
their messages arrive: at start it checks the gains against the declared ``ahrs_rate``,
``dvl_rate`` and ``control_rate`` and refuses to start beyond the bound (exit status 2; also a
runtime change of a gain or ``control_rate`` is refused); while running the supervisor measures the
AHRS and DVL stamp intervals and outputs τ = 0 (``safe``) while they are beyond it
(``/diagnostics`` entry ``sampling``). ``sampled_data_check: warn`` only warns.

Managed node (:mod:`auv_homing_ros.ros.managed`): ``configure`` does what is above up to the
subscriptions and the watchdog; ``activate`` lets wrenches flow; ``deactivate`` publishes one zero
wrench, then nothing; while not active ``controller/state`` is the lifecycle state
(``unconfigured``, ``inactive``, ``finalized``). ``autostart`` (default true) configures and
activates at start. Every way out of the process — a stop request, a refused configuration, an
exception, a lifecycle shutdown — publishes a zero wrench first (:meth:`before_exit`).
"""

from __future__ import annotations

import math
import sys
import time
from collections import Counter
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from geometry_msgs.msg import TwistWithCovarianceStamped, Vector3Stamped
from sensor_msgs.msg import Imu, Range
from std_msgs.msg import Float64MultiArray, String
from std_srvs.srv import SetBool

from auv_homing_ros.core.control import ControlGains, HomingController
from auv_homing_ros.errors import ConfigError
from auv_homing_ros.interfaces import conversions as conv
from auv_homing_ros.interfaces import topics
from auv_homing_ros.ros.input_order import AfterEarlierInputs
from auv_homing_ros.ros.managed import ManagedNode
from auv_homing_ros.ros.params import StatusReport, parameter_error, steady_clock
from auv_homing_ros.ros.process import run_node
from auv_homing_ros.settings.files import config_dir, load_array_file, load_vehicle, preset_file
from auv_homing_ros.settings.registry import group_settings, node_settings
from auv_homing_ros.settings.sampling import CHECK, problem_of_values
from auv_homing_ros.settings.values import control_gains
from auv_homing_ros.supervision.feed import CommandTiming, HeldPing
from auv_homing_ros.supervision.supervisor import InputOutcome, Supervisor, SupervisorParams

#: The law's settings (node parameters a running controller may change).
_LAW = tuple(s.name for s in group_settings("law"))
#: How long after start a final zero wrench waits for a subscriber to be discovered [s wall]: with
#: both cores busy discovery took more than 3 s in 2 of 30 refused starts, none of 30 more than 5 s.
_DISCOVERY_WAIT = 5.0

__all__ = ["HomingControllerNode", "main"]


class HomingControllerNode(ManagedNode):
    """The controller node (see the module docstring)."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("controller", **kwargs)
        # Created first, so that every way out can command zero (a refused configuration too); a
        # plain publisher, as a LifecyclePublisher drops what is published while not active.
        self._wrench_pub = topics.CONTROLLER_WRENCH.create_publisher(self)
        self._state_pub = topics.CONTROLLER_STATE.create_publisher(self)
        self._started = time.monotonic()
        self._state = ""
        self._silenced = False  # the last wrench published was a final zero (deactivate, exit)
        self._last_tau = np.zeros(3)
        self.frames = conv.Frames.create("ned_frd")  # until configure reads frame_convention

    def declared(self) -> None:
        """Runtime law changes apply once configured."""
        self.params.on_change(self._on_parameters)

    def configure(self) -> None:
        """Array, vehicle, law and supervisor; the inputs, the watchdog and ~/enable."""
        p = self.params
        try:
            array = load_array_file(preset_file(p["array"], config_dir() / "arrays"), p["sound_speed"])
        except ConfigError as exc:
            raise parameter_error(self, "array", exc) from exc
        try:
            vehicle = load_vehicle(p["vehicle"])
        except ConfigError as exc:
            raise parameter_error(self, "vehicle", exc) from exc
        sup_params = SupervisorParams({s.name: p[s.name] for s in group_settings(*SupervisorParams.GROUPS)})
        self.frames = conv.Frames.create(p["frame_convention"], body_frame_id=p["body_frame_id"])
        self._convention = self.frames.convention
        law = HomingController(array.model, vehicle, self._gains())
        self.sup = Supervisor(
            array,
            law,
            sup_params,
            enabled=bool(p["start_enabled"]),
            geometry_verified=not p["require_geometry"],
            mounts=conv.sensor_mounts(p.values, self.frames),
        )
        self.sup.warm_up()
        self._set_control_period()

        self._sim_time = bool(self.get_parameter("use_sim_time").value)
        # Receipt stamps, held pings and command times (shared with auv-homing rerun).
        self._timing = CommandTiming(float(p["stamp_skew"]))
        self._bad_messages: Counter[str] = Counter()
        self._last_warned: dict[tuple[str, str], float] = {}
        self._last_ahrs_wall: float | None = None
        self._last_publish_wall = -math.inf
        self._last_tau = np.zeros(3)
        self._last_V1 = math.nan
        self._commands = 0
        self._ahrs_in = AfterEarlierInputs(self, self._handle_imu, str(p["executor"]))  # "Input order"

        topics.USBL_TDOA.create_subscription(self, self._on_tdoa)
        topics.USBL_DIRECTION.create_subscription(self, self._on_direction)
        topics.DVL_VELOCITY.create_subscription(self, self._on_dvl_ground)
        topics.DVL_WATER_VELOCITY.create_subscription(self, self._on_dvl_water)
        topics.AHRS_IMU.create_subscription(self, self._on_imu)
        topics.USBL_RANGE.create_subscription(self, self._on_range)
        if p["require_geometry"]:
            topics.USBL_GEOMETRY.create_subscription(self, self._on_geometry)
        self.create_service(SetBool, "~/enable", self._on_enable)
        self.create_timer(float(p["watchdog_period"]), self._watchdog, clock=steady_clock())
        pings = (topics.USBL_DIRECTION if self.sup.direction_input else topics.USBL_TDOA).name
        self.get_logger().info(
            f"array {p['array']!r} (fingerprint {array.fingerprint()}), vehicle {p['vehicle']!r}, "
            f"{self.sup.law_name}; pings from {pings}; homing "
            f"{'enabled' if self.sup.enabled else 'disabled'}; timeouts on "
            f"{'sim' if self._sim_time else 'steady'} time"
            + ("; waiting for usbl/geometry" if p["require_geometry"] else "")
        )

    def _gains(self) -> ControlGains:
        return control_gains({name: self.params[name] for name in _LAW})

    def _set_control_period(self) -> None:
        """Give the supervisor's sampled-data check the control period; warn if beyond the bound.

        The declared rates beyond the bound are refused by the parameters (a registry rule) unless
        ``sampled_data_check`` is ``warn``: then this logs it.
        """
        rate = float(self.params["control_rate"])
        self.sup.sampling.control_period = 1.0 / rate if rate > 0.0 else None
        values = {s.key: self.params[s.name] for s in node_settings("controller")}
        problem = problem_of_values({**values, CHECK: "refuse"}, lambda key: key.split(".", 1)[1])
        if problem is not None:
            self.get_logger().warning(f"beyond the sampled-data bound, homing anyway: {problem}")

    def _on_parameters(self, changed: Mapping[str, Any]) -> None:
        if changed.keys() & set(_LAW) and self.label in ("inactive", "active"):
            old = self.sup.controller
            law = HomingController(old.usbl, old.vehicle, self._gains())
            self.sup.controller = law
            self.sup.gains = law.gains
            self.get_logger().info(f"law updated: {dict(changed)}")
        if changed.keys() & {*_LAW, "control_rate"}:
            self._set_control_period()

    # ---------------------------------------------------------------------------------------------
    # Clocks

    def _now(self) -> float:
        """The supervisor's time [s]: steady time (CLOCK_MONOTONIC), or sim time under use_sim_time."""
        return self._ros_now() if self._sim_time else time.monotonic()

    def _clocks(self) -> tuple[float, float]:
        """``(now, clock)``: the supervisor's time and the receipt time on the stamps' clock (ROS) [s]."""
        now = self._now()
        return now, now if self._sim_time else self._ros_now()

    def _ros_now(self) -> float:
        """The node's ROS clock [s] (the time base of the header stamps)."""
        return float(self.get_clock().now().nanoseconds) * 1e-9

    # ---------------------------------------------------------------------------------------------
    # Inputs: one conversion, one supervisor call

    def _refused(self, source: str, out: InputOutcome) -> None:
        """Warn about a refused sample and a clock jump, at most once per warn_period per input and reason."""
        if out.accepted and not out.reason:
            return
        key, wall = (source, out.reason), time.monotonic()
        if wall - self._last_warned.get(key, -math.inf) >= float(self.params["warn_period"]):
            self._last_warned[key] = wall
            what = "rejected " if not out.accepted else ""
            self.get_logger().warning(f"{what}{source} ({out.reason}): {out.detail}")

    def _on_geometry(self, msg: String) -> None:
        """Before the first match a differing geometry stops the node; after it, safe until it matches."""
        verified, mismatched = self.sup.geometry_verified, self.sup.geometry_mismatch is not None
        try:
            info = conv.parse_geometry(msg)
        except conv.MessageError as exc:
            if not verified:
                raise ConfigError(
                    f"refusing to start: cannot read usbl/geometry from the driver: {exc}"
                ) from exc
            self.sup.refuse_geometry(f"cannot read usbl/geometry: {exc}")
            self._geometry_refused("?", f"cannot read usbl/geometry: {exc}", mismatched)
            return
        problem = self.sup.verify_geometry(info.array, info.fingerprint)
        if problem is None:
            if not verified or mismatched:
                again = " again: homing may resume" if verified else ""
                self.get_logger().info(
                    f"usbl/geometry matches (fingerprint {info.fingerprint}, {info.source!r}){again}"
                )
        elif not verified:
            raise ConfigError(
                f"refusing to start: the driver's usbl/geometry ({info.source!r}) differs from this "
                f"controller's array (parameter 'array' = {self.params['array']!r}): {problem}. Give both "
                "nodes the same array file and sound_speed."
            )
        else:
            self._geometry_refused(info.source, problem, mismatched)
        if not verified:
            self._set_state()  # no longer waiting: the state word says the controller is ready

    def _geometry_refused(self, source: str, problem: str, already: bool) -> None:
        self.get_logger().error(
            f"usbl/geometry ({source!r}) differs from the verified array (parameter 'array' = "
            f"{self.params['array']!r}, kept): zero wrench until a matching usbl/geometry: {problem}",
            throttle_duration_sec=float(self.params["warn_period"]),
        )
        if not already:
            self._command(self._ros_now())  # zero the thrusters now, not at the next AHRS sample

    def _on_tdoa(self, msg: Float64MultiArray) -> None:
        """Hold the newest ``usbl/tdoa`` with its receipt times (:meth:`_take_ping` checks it)."""
        if self.sup.direction_input:
            return  # the law takes usbl/direction
        try:
            stamp, tdoa = conv.parse_tdoa_stamped(msg)
        except conv.MessageError as exc:
            self._bad_messages["tdoa"] += 1  # counted here: it never reaches the supervisor
            self.get_logger().warning(
                f"rejected tdoa (bad_message): {exc}", throttle_duration_sec=float(self.params["warn_period"])
            )
            return
        now, clock = self._clocks()
        # The ping's own stamp; without one the reception time on the ROS clock, strictly increasing.
        stamp = self._timing.tdoa_stamp(clock, stamp)
        self._timing.hold_ping(HeldPing(stamp, tdoa, now, clock))
        self._sim_watchdog(now)

    def _on_direction(self, msg: Vector3Stamped) -> None:
        if not self.sup.direction_input:
            return  # the law takes usbl/tdoa
        s = conv.parse_direction_sample(msg, self._convention)
        now, clock = self._clocks()
        self._timing.hold_ping(HeldPing(s.stamp, s, now, clock))
        self._sim_watchdog(now)

    def _take_ping(self) -> None:
        """Hand the held ping, if any, to the supervisor (at its receipt times)."""
        ping = self._timing.take_ping()
        if ping is None:
            return
        if self.sup.direction_input:
            d = ping.value
            out = self.sup.on_direction(
                ping.stamp, d.d, received=ping.received, frame_id=d.frame_id, clock=ping.clock
            )
            self._refused("direction", out)
        else:
            self._refused(
                "tdoa", self.sup.on_tdoa(ping.stamp, ping.value, received=ping.received, clock=ping.clock)
            )

    def _on_dvl(self, msg: TwistWithCovarianceStamped, ground: bool) -> None:
        s = conv.parse_twist(msg, self._convention)
        cov = s.covariance[:3, :3]  # [0, 0] = −1 (sender: invalid) is rejected by the supervisor
        now, clock = self._clocks()
        on = self.sup.on_dvl_ground if ground else self.sup.on_dvl_water
        out = on(s.stamp, s.linear, cov, received=now, frame_id=s.frame_id, clock=clock)
        self._refused("dvl_ground" if ground else "dvl_water", out)
        self._sim_watchdog(now)

    def _on_dvl_ground(self, msg: TwistWithCovarianceStamped) -> None:
        self._on_dvl(msg, ground=True)

    def _on_dvl_water(self, msg: TwistWithCovarianceStamped) -> None:
        self._on_dvl(msg, ground=False)

    def _on_range(self, msg: Range) -> None:
        stamp, range_m = conv.parse_range(msg)
        now, clock = self._clocks()
        self._refused("range", self.sup.on_range(stamp, range_m, received=now, clock=clock))
        self._sim_watchdog(now)

    def _on_imu(self, msg: Imu) -> None:
        """An AHRS sample: handled after the inputs received before it (see "Input order")."""
        self._last_ahrs_wall = time.monotonic()  # received: the stall check must not fire while it waits
        self._ahrs_in(msg)

    def _handle_imu(self, msg: Imu) -> None:
        """One AHRS sample: one supervisor command (unless decimated), one wrench."""
        s = conv.parse_imu(msg, self._convention)
        self._last_ahrs_wall = wall = time.monotonic()
        now, clock = self._clocks()
        if self.sup.stalled:
            self.sup.set_stalled(False)
            self.get_logger().info("AHRS messages again after a stall")
        out = self.sup.on_ahrs(s.stamp, s.q, s.omega, received=now, frame_id=s.frame_id, clock=clock)
        self._refused("ahrs", out)
        self._take_ping()
        if self._timing.ahrs_due(s.stamp, float(self.params["control_rate"])):
            self._command(s.stamp, now, wall)

    # ---------------------------------------------------------------------------------------------
    # Output: one supervisor command, one wrench, the state

    def _sim_watchdog(self, now: float) -> None:
        """Under use_sim_time: command when none was made for ahrs_timeout + watchdog_period [s sim].

        (Longer than one AHRS period, so that it never adds commands between regular AHRS samples; before
        the first command the quiet time counts from the first input.)
        """
        quiet = float(self.params["ahrs_timeout"]) + float(self.params["watchdog_period"])
        if self._sim_time and self._timing.watchdog_due(now, quiet):
            self._command(now, now)  # under sim time the node's clock is the supervisor's

    def _command(self, stamp: float, now: float | None = None, wall: float | None = None) -> None:
        """Ask the supervisor, publish the wrench stamped ``stamp`` [s] and the state if it changed.

        ``now`` is the supervisor's time and ``wall`` the steady time [s], when the caller has read them.
        Only while active.
        """
        self._take_ping()
        if not self.active:
            return
        now = self._now() if now is None else now
        self._timing.commanded(now)
        tau, _, out = self.sup.command(now)
        self._wrench_pub.publish(
            conv.build_wrench(float(tau[0]), float(tau[1]), float(tau[2]), stamp, self.frames)
        )
        self._last_tau = tau
        self._last_publish_wall = time.monotonic() if wall is None else wall
        self._commands += 1
        if out is not None:
            self._last_V1 = float(out.V1)
        self._set_state()

    def _set_state(self) -> None:
        word = self.sup.state.value if self.active else self.label
        if word != self._state:
            if self._state:
                self.get_logger().info(f"state: {word} ({self.sup.reason if self.active else 'lifecycle'})")
            self._state = word
            self._state_pub.publish(conv.build_state(word))

    # ---------------------------------------------------------------------------------------------
    # Lifecycle and exit: a zero wrench, then silence

    def activate(self) -> None:
        """Wrenches flow from the next AHRS sample (or watchdog) on."""
        self._silenced = False

    def deactivate(self) -> None:
        """One zero wrench now, then nothing until activated again."""
        self._publish_zero()

    def lifecycle_changed(self) -> None:
        """Publish the lifecycle state (or, once active, the supervisor's) on controller/state."""
        self._set_state()

    def before_exit(self) -> None:
        """The final zero wrench, unless the last wrench published already was one."""
        if self._silenced:
            return
        # Right after start no reader may have been discovered yet (0.3-1.9 s measured on loopback,
        # over 3 s under load): wait for one, at most until _DISCOVERY_WAIT after start. run_node then
        # waits for reliable readers to acknowledge the zero (best-effort readers may miss it).
        pub = self._wrench_pub
        while pub.get_subscription_count() == 0 and time.monotonic() - self._started < _DISCOVERY_WAIT:
            time.sleep(0.01)
        if pub.get_subscription_count() == 0:
            self.get_logger().warning(
                f"no reader of {pub.topic_name} discovered within {_DISCOVERY_WAIT:g} s of start: "
                "the final zero wrench may reach no one"
            )
        self._publish_zero()

    def _publish_zero(self) -> None:
        self._wrench_pub.publish(conv.build_wrench(0.0, 0.0, 0.0, self._ros_now(), self.frames))
        self._last_tau = np.zeros(3)
        self._silenced = True

    def _watchdog(self) -> None:
        """Steady-clock timer: command when the AHRS went quiet, so stale inputs give τ = 0."""
        wall = time.monotonic()
        if self._sim_time:
            last = self._last_ahrs_wall
            if last is not None and wall - last > float(self.params["stall_timeout"]):
                if not self.sup.stalled:
                    self.sup.set_stalled(True)
                    self.get_logger().error(
                        f"no AHRS message for {wall - last:.2f} s wall time (simulator or /clock stopped): "
                        "safe output"
                    )
                self._command(self._ros_now())
        elif wall - self._last_publish_wall >= float(self.params["watchdog_period"]):
            self._command(self._ros_now())

    def _on_enable(self, request: SetBool.Request, response: SetBool.Response) -> SetBool.Response:
        self.sup.set_enabled(bool(request.data))
        if not request.data:
            self._command(self._ros_now())  # zero the thrusters now, not at the next AHRS sample
        response.success = True
        response.message = f"homing {'enabled' if self.sup.enabled else 'disabled'}; state {self._state}"
        self.get_logger().info(response.message)
        return response

    # ---------------------------------------------------------------------------------------------
    # Diagnostics: the supervisor's entries, the node's values on ``homing``

    def reports(self) -> Sequence[StatusReport]:
        """The supervisor's entries; the node's values on ``homing``; the state again (latched)."""
        reports: list[StatusReport] = []
        for e in self.sup.diagnostics(self._now()):
            values: dict[str, object] = dict(e.values)
            if e.name == "homing":
                values.update(
                    {
                        "published_state": self._state,
                        "enabled": self.sup.enabled,
                        "fingerprint": self.sup.array.fingerprint(),
                        "law": self.sup.law_name,
                        "wrenches": self._commands,
                        "tau_u": float(self._last_tau[0]),
                        "tau_q": float(self._last_tau[1]),
                        "tau_r": float(self._last_tau[2]),
                        "V1": self._last_V1,
                        "control_rate": float(self.params["control_rate"]),
                        "clock": "sim" if self._sim_time else "steady",
                        **{f"bad_messages_{k}": n for k, n in sorted(self._bad_messages.items())},
                        f"{self.sup.tdoa_in.name}_superseded": self._timing.superseded,
                    }
                )
            reports.append(StatusReport(e.level, e.name, e.message, values))
        self._state_pub.publish(conv.build_state(self._state))
        return reports


def main(args: Sequence[str] | None = None) -> int:
    """Entry point of the ``controller`` executable."""
    return run_node(HomingControllerNode, args)


if __name__ == "__main__":
    sys.exit(main())
