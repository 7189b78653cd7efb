"""The controller node's supervisor and law on logged messages, without ROS (``auv-homing rerun``).

:class:`Replay` makes, message by message, the calls the ``controller`` node makes: one
:class:`~auv_homing_ros.supervision.supervisor.Supervisor` around the law of eqs. 11 and 13, the
node's receipt stamps, held pings (the newest ping handed over after the next AHRS sample or at a
command), decimation and sim-time watchdog (:mod:`~auv_homing_ros.supervision.feed`), and the
supervisor's stamp rule with the receipt time on the node's clock.
:func:`events_of` puts a log's inputs in the order the node received them (the senders' source
timestamps) with the ``/clock`` messages that set its time; :func:`controller_settings` is what the
node ran with, from the scenario and the logged geometry; :func:`rebuild_tdoa` gives a log without
``usbl/tdoa`` the TDOAs the driver published (its ping check of the logged arrivals).
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from auv_homing_ros.core.control import ControlGains, ControlOutput, HomingController
from auv_homing_ros.core.usbl import UsblArray
from auv_homing_ros.core.vehicle import VehicleParams
from auv_homing_ros.errors import ConfigError
from auv_homing_ros.interfaces import conversions as cv
from auv_homing_ros.log.streams import LoggedInput, LoggedStreams
from auv_homing_ros.settings.param_files import node_values
from auv_homing_ros.settings.registry import node_setting, node_settings
from auv_homing_ros.settings.scenario import load_scenario
from auv_homing_ros.supervision.feed import CommandTiming, HeldPing
from auv_homing_ros.supervision.mounting import SensorMounts
from auv_homing_ros.supervision.ping_check import TdoaChecker, TdoaCheckParams, TdoaFit
from auv_homing_ros.supervision.supervisor import Supervisor, SupervisorParams

__all__ = [
    "Command",
    "ControllerSettings",
    "Event",
    "Replay",
    "Tick",
    "build_controller",
    "controller_settings",
    "events_of",
    "rebuild_tdoa",
]


# --------------------------------------------------------------------------------------------------
# Settings


@dataclass(frozen=True)
class ControllerSettings:
    """What the controller ran with, as far as the scenario (and overrides) and the log tell."""

    array: UsblArray
    array_source: str
    vehicle: VehicleParams
    gains: ControlGains
    supervision: SupervisorParams
    ping_check: TdoaCheckParams
    control_rate: float
    """The node's ``control_rate`` [Hz] (a node setting: the registry default)."""
    quiet: float
    """``ahrs_timeout + watchdog_period`` [s]: the node's sim-time watchdog."""
    stall_timeout: float
    """The node's ``stall_timeout`` [s wall] (sim time: no AHRS for this long → stalled, zero wrenches)."""
    mounts: SensorMounts
    """The sensors' mountings and frame ids (``*_frame_id``, ``*_mount_rpy_deg``, ``*_lever_arm``)."""


def controller_settings(
    scenario: str | os.PathLike[str],
    overrides: Sequence[str],
    geometry: Any,
    params: Mapping[str, Any] | None = None,
    convention: str = "ned_frd",
) -> ControllerSettings:
    """The settings of ``scenario`` with ``overrides``; the logged ``usbl/geometry`` is the array if given.

    ``params`` are the controller's node-only parameters the run had (``control_rate``, the sensors'
    mountings…; the registry defaults otherwise), in the frames of ``frame_convention`` (default:
    ``convention``, the log's). The scenario's settings come from the scenario and ``overrides`` only.

    Raises:
        ConfigError: a bad scenario, override or parameter, or a parameter that is a scenario setting.

    """
    scn = load_scenario(Path(scenario), overrides=list(overrides))
    if geometry is not None:
        array, source = geometry.array, f"log usbl/geometry ({geometry.source or 'unnamed'})"
    else:
        array, source = scn.array, f"scenario {scn.source}"
    supervision = SupervisorParams(scn.settings(*SupervisorParams.GROUPS)).validated()
    given = node_values("controller", dict(params or {}), "--param controller")
    defaults = {s.name: s.default for s in node_settings("controller") if s.has_default}
    for name in given:
        s = node_setting("controller", name)
        if s is not None and s.scenario:
            raise ConfigError(f"--param controller.{name}: a scenario setting; give it as --set {s.key}=...")
    values = {**defaults, "frame_convention": convention, **given}
    frames = cv.Frames.create(values["frame_convention"], body_frame_id=values["body_frame_id"])

    return ControllerSettings(
        array=array,
        array_source=source,
        vehicle=scn.vehicle,
        gains=scn.gains,
        supervision=supervision,
        ping_check=supervision.tdoa_check,
        control_rate=float(values["control_rate"]),
        quiet=supervision.ahrs_timeout + float(values["watchdog_period"]),
        stall_timeout=float(values["stall_timeout"]),
        mounts=cv.sensor_mounts(values, frames),
    )


def build_controller(
    scenario: str | os.PathLike[str], overrides: Sequence[str], geometry: Any
) -> tuple[HomingController, str]:
    """Return the law of ``scenario`` with ``overrides`` and where its array came from (see above)."""
    s = controller_settings(scenario, overrides, geometry)
    return HomingController(s.array.model, s.vehicle, s.gains), s.array_source


def rebuild_tdoa(streams: LoggedStreams, check: TdoaCheckParams, array: UsblArray) -> int:
    """Give a log without ``usbl/tdoa`` the TDOAs the driver published: the ping check of its arrivals.

    Each ``usbl/arrivals`` message the driver's check (:class:`~.ping_check.TdoaChecker`) accepts
    becomes a ``tdoa`` input with the accepted fit's Δ_eq and the arrivals' ping stamp (as the driver
    stamps ``usbl/tdoa``), sent when its arrivals were. Returns the
    number rebuilt. Does nothing when the log has ``usbl/tdoa``.
    """
    if streams.has("tdoa"):
        return 0
    checker = TdoaChecker(array, check)
    rebuilt = []
    for i in streams.inputs:
        if i.role != "arrivals" or np.asarray(i.value).shape != (array.n_receivers,):
            continue
        fit = checker.arrivals(i.value)
        if isinstance(fit, TdoaFit):
            rebuilt.append(i._replace(role="tdoa", value=fit.tdoa_equivalent))
            streams.tdoa.append((i.log_ns, fit.tdoa_equivalent))
    streams.inputs.extend(rebuilt)
    return len(rebuilt)


# --------------------------------------------------------------------------------------------------
# The replay


class Tick(NamedTuple):
    """A ``/clock`` message: when it was sent and the sim time it carries [ns]."""

    publish_ns: int
    ns: int


Event = LoggedInput | Tick


class Command(NamedTuple):
    """One command of the replay, as the node would have published it."""

    stamp_ns: int
    tau: np.ndarray
    state: str
    reason: str
    out: ControlOutput | None
    event: int
    """Index (in the replay's event list) of the message that made the command."""


class Replay:
    """The controller node's calls on a supervisor, message by message (``HomingControllerNode._on_*``)."""

    def __init__(self, settings: ControllerSettings, sim_time: bool) -> None:
        law = HomingController(settings.array.model, settings.vehicle, settings.gains)
        self.sup = Supervisor(settings.array, law, settings.supervision, mounts=settings.mounts)
        self.settings = settings
        self.sim_time = sim_time
        self.timing = CommandTiming(settings.supervision.stamp_skew)
        self.clock_ns = 0
        self.commands: list[Command] = []

    def feed(self, index: int, event: Event) -> None:
        """Take the ``index``-th event: set the clock, or make the node's call (and maybe a command)."""
        if isinstance(event, Tick):
            self.clock_ns = event.ns
            return
        now = float(self.clock_ns) * 1e-9 if self.sim_time else event.log_ns * 1e-9
        # The receipt time on the stamps' clock: the node's ROS clock, which is its supervisor clock
        # under sim time; without /clock the recorder's receive time stands for both.
        sup, role, clock, frame = self.sup, event.role, now, event.frame_id
        if role == "tdoa" and not sup.direction_input:
            ping = None if math.isnan(event.stamp) else event.stamp
            self.timing.hold_ping(HeldPing(self.timing.tdoa_stamp(clock, ping), event.value, now, clock))
        elif role == "direction" and sup.direction_input:
            self.timing.hold_ping(HeldPing(event.stamp, (event.value, frame), now, clock))
        elif role in ("dvl_ground", "dvl_water"):
            v, cov = event.value
            (sup.on_dvl_ground if role == "dvl_ground" else sup.on_dvl_water)(
                event.stamp, v, cov, received=now, frame_id=frame, clock=clock
            )
        elif role == "range":
            sup.on_range(event.stamp, event.value, received=now, clock=clock)
        elif role == "ahrs":
            q, omega = event.value
            sup.on_ahrs(event.stamp, q, omega, received=now, frame_id=frame, clock=clock)
            self._take_ping()
            if self.timing.ahrs_due(event.stamp, self.settings.control_rate):
                self._command(event.stamp, now, index)
            return  # the node's AHRS callback has no watchdog check
        else:
            return
        if self.sim_time and self.timing.watchdog_due(now, self.settings.quiet):
            self._command(now, now, index)

    def _take_ping(self) -> None:
        """Hand the held ping to the supervisor, as the node's ``_take_ping``."""
        ping = self.timing.take_ping()
        if ping is None:
            return
        if self.sup.direction_input:
            d, frame = ping.value
            self.sup.on_direction(ping.stamp, d, received=ping.received, frame_id=frame, clock=ping.clock)
        else:
            self.sup.on_tdoa(ping.stamp, ping.value, received=ping.received, clock=ping.clock)

    def _command(self, stamp: float, now: float, index: int) -> None:
        self._take_ping()
        self.timing.commanded(now)
        tau, state, out = self.sup.command(now)
        self.commands.append(Command(round(stamp * 1e9), tau, state.value, self.sup.reason, out, index))


def events_of(streams: LoggedStreams) -> list[Event]:
    """The controller's inputs (TDOAs or directions, not arrivals) and the clock, in the order sent."""
    events: list[tuple[int, int, Event]] = [
        (i.publish_ns, n, i) for n, i in enumerate(streams.inputs) if i.role != "arrivals"
    ]
    events += [(pub, -1, Tick(pub, ns)) for pub, ns in streams.clock]  # a tick first at equal times
    events.sort(key=lambda e: (e[0], e[1]))
    return [e[2] for e in events]
