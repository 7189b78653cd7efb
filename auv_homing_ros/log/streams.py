"""The controller's streams of a log in the paper's frames, as the re-run and the log figures read them."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np
from rclpy.serialization import deserialize_message

from auv_homing_ros.errors import LogFileError
from auv_homing_ros.interfaces import conversions as cv
from auv_homing_ros.interfaces.msgtypes import message_class
from auv_homing_ros.interfaces.topics import (
    AHRS_IMU,
    CLOCK,
    CONTROLLER_STATE,
    CONTROLLER_WRENCH,
    DVL_VELOCITY,
    DVL_WATER_VELOCITY,
    SIM_GROUND_TRUTH,
    USBL_ARRIVALS,
    USBL_DIRECTION,
    USBL_GEOMETRY,
    USBL_RANGE,
    USBL_TDOA,
    spec_for,
)
from auv_homing_ros.log.reader import LogReader, RawMessage

__all__ = [
    "OPTIONAL_ROLES",
    "PING_ROLES",
    "REQUIRED_ROLES",
    "LoggedInput",
    "LoggedStreams",
    "find_topics",
    "infer_convention",
    "read_streams",
]

#: Roles the re-run needs (relative topic names); ``usbl/tdoa`` may be replaced by ``usbl/arrivals``
#: or ``usbl/direction`` (the ping sources, :data:`PING_ROLES`).
REQUIRED_ROLES = tuple(
    t.name for t in (USBL_TDOA, DVL_VELOCITY, DVL_WATER_VELOCITY, AHRS_IMU, CONTROLLER_WRENCH)
)
#: Roles used when present.
OPTIONAL_ROLES = tuple(
    t.name
    for t in (
        USBL_ARRIVALS,
        USBL_DIRECTION,
        USBL_RANGE,
        USBL_GEOMETRY,
        CONTROLLER_STATE,
        SIM_GROUND_TRUTH,
        CLOCK,
    )
)
#: Any one of these is a ping source the re-run can use.
PING_ROLES = (USBL_TDOA.name, USBL_ARRIVALS.name, USBL_DIRECTION.name)
#: The controller's inputs: role → the name the re-run gives them.
INPUT_NAMES = {
    USBL_TDOA.name: "tdoa",
    USBL_ARRIVALS.name: "arrivals",
    DVL_VELOCITY.name: "dvl_ground",
    DVL_WATER_VELOCITY.name: "dvl_water",
    AHRS_IMU.name: "ahrs",
    USBL_RANGE.name: "range",
    USBL_DIRECTION.name: "direction",
}


def find_topics(reader: LogReader, roles: Iterable[str] = REQUIRED_ROLES + OPTIONAL_ROLES) -> dict[str, str]:
    """Map each role (``usbl/tdoa``…) to the log's topic for it (any namespace).

    Raises:
        LogFileError: a required role is missing (``usbl/tdoa`` only when ``usbl/arrivals`` and
            ``usbl/direction`` are missing too), or a role appears in several namespaces.

    """
    found: dict[str, list[str]] = {}
    for topic in reader.topic_types():
        spec = spec_for(topic)
        if spec is not None:
            found.setdefault(spec.name, []).append(topic)
    out = {}
    for role in roles:
        topics = found.get(role, [])
        if len(topics) > 1:
            raise LogFileError(f"{reader.path} has {role} in several namespaces ({', '.join(topics)})")
        if topics:
            out[role] = topics[0]
    for role in REQUIRED_ROLES:
        if role in out or (role == USBL_TDOA.name and out.keys() & set(PING_ROLES)):
            continue
        extra = (
            f" (nor {USBL_ARRIVALS.name} to rebuild it from, nor {USBL_DIRECTION.name})"
            if role == USBL_TDOA.name
            else ""
        )
        raise LogFileError(
            f"{reader.path} has no {role} topic{extra}; a re-run needs {', '.join(REQUIRED_ROLES)}"
        )
    return out


def infer_convention(body_frame_id: str) -> str:
    """Return ``ned_frd`` or ``enu_flu`` for a body frame id (``*_frd`` → NED/FRD, else REP-103)."""
    fid = body_frame_id.lower()
    if fid.endswith("_frd") or fid.endswith("_ned"):
        return "ned_frd"
    return "enu_flu" if fid else "ned_frd"


class LoggedInput(NamedTuple):
    """One message the controller takes, as logged: what it is, when it was sent, what it holds.

    ``role`` is ``tdoa``, ``arrivals``, ``direction``, ``dvl_ground``, ``dvl_water``, ``ahrs`` or ``range``;
    ``publish_ns`` the sender's source timestamp (the order the controller received them in, since
    senders on one machine share the system clock); ``stamp`` the header stamp [s], for ``tdoa`` and
    ``arrivals`` the ping stamp of ``layout.data_offset`` (NaN without one). ``value``: Δ (M,) or
    arrivals (N,) [s]; a unit direction (3,) in the axes of ``frame_id``; ``(v (3,) FRD [m/s],
    covariance 3×3)``; ``(q (4,) FRD→NED, ω (3,) FRD [rad/s])``; range [m]. ``frame_id``: the header's
    (``None`` for the inputs the controller does not check by frame: Δ, arrivals, range).
    """

    role: str
    log_ns: int
    publish_ns: int
    stamp: float
    value: Any
    frame_id: str | None = None


@dataclass
class LoggedStreams:
    """The logged streams in the paper's frames (what :func:`read_streams` returns).

    Attributes:
        start_ns: the log's first message time. convention: frames read.
        inputs: every controller input in file order (:class:`LoggedInput`).
        clock: ``(publish_ns, clock ns)`` of every ``/clock`` message (empty: a wall-clock log).
        tdoa, velocity, water_velocity, imu: per stream ``(log_ns, value)`` for figures: Δ (M,) [s]
            (:func:`~auv_homing_ros.log.rerun.rebuild_tdoa` fills it from the arrivals of a log without
            ``usbl/tdoa``), valid v and v_r (3,) FRD [m/s], ``(q, ω)``.
        wrench: ``(log_ns, publish_ns, header stamp [ns], τ (3,))``. states: ``(log_ns, publish_ns, word)``.
        truth: ``(log_ns, OdometrySample)``. geometry: the logged ``usbl/geometry`` (GeometryInfo).

    """

    start_ns: int
    convention: str
    inputs: list[LoggedInput] = field(default_factory=list)
    clock: list[tuple[int, int]] = field(default_factory=list)
    tdoa: list[tuple[int, np.ndarray]] = field(default_factory=list)
    velocity: list[tuple[int, np.ndarray]] = field(default_factory=list)
    water_velocity: list[tuple[int, np.ndarray]] = field(default_factory=list)
    imu: list[tuple[int, tuple[np.ndarray, np.ndarray]]] = field(default_factory=list)
    wrench: list[tuple[int, int, int, np.ndarray]] = field(default_factory=list)
    states: list[tuple[int, int, str]] = field(default_factory=list)
    truth: list[tuple[int, Any]] = field(default_factory=list)
    geometry: Any = None
    bad_messages: int = 0
    """``usbl/tdoa`` or ``usbl/arrivals`` messages with a wrong layout (skipped, as the nodes do)."""

    def has(self, role: str) -> bool:
        """Whether any input of ``role`` (``tdoa``, ``arrivals``…) was logged."""
        return any(i.role == role for i in self.inputs)


def _read_one(streams: LoggedStreams, role: str, raw: RawMessage, msg: Any, conv: cv.FrameConvention) -> None:
    t, pub = raw.log_time_ns, raw.publish_time_ns
    name = INPUT_NAMES.get(role)
    if role in (USBL_TDOA.name, USBL_ARRIVALS.name):
        stamped = cv.parse_tdoa_stamped(msg) if role == USBL_TDOA.name else cv.parse_arrivals_stamped(msg)
        stamp, value = stamped
        streams.inputs.append(LoggedInput(str(name), t, pub, float("nan") if stamp is None else stamp, value))
        if role == USBL_TDOA.name:
            streams.tdoa.append((t, value))
    elif role in (DVL_VELOCITY.name, DVL_WATER_VELOCITY.name):
        s = cv.parse_twist(msg, conv)
        twist = (s.linear, s.covariance[:3, :3])
        streams.inputs.append(LoggedInput(str(name), t, pub, s.stamp, twist, s.frame_id))
        if s.linear_valid:
            (streams.velocity if role == DVL_VELOCITY.name else streams.water_velocity).append((t, s.linear))
    elif role == AHRS_IMU.name:
        imu = cv.parse_imu(msg, conv)
        streams.inputs.append(LoggedInput("ahrs", t, pub, imu.stamp, (imu.q, imu.omega), imu.frame_id))
        streams.imu.append((t, (imu.q, imu.omega)))
    elif role == USBL_DIRECTION.name:
        d = cv.parse_direction_sample(msg, conv)
        streams.inputs.append(LoggedInput("direction", t, pub, d.stamp, d.d, d.frame_id))
    elif role == USBL_RANGE.name:
        stamp, range_m = cv.parse_range(msg)
        streams.inputs.append(LoggedInput("range", t, pub, stamp, range_m))
    elif role == CLOCK.name:
        streams.clock.append((pub, msg.clock.sec * 1_000_000_000 + msg.clock.nanosec))
    elif role == CONTROLLER_WRENCH.name:
        stamp_ns = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        streams.wrench.append((t, pub, stamp_ns, cv.parse_wrench(msg, conv).tau))
    elif role == CONTROLLER_STATE.name:
        streams.states.append((t, pub, cv.parse_state(msg)))
    elif role == SIM_GROUND_TRUTH.name:
        streams.truth.append((t, cv.parse_odometry(msg, conv)))
    elif role == USBL_GEOMETRY.name and streams.geometry is None:
        streams.geometry = cv.parse_geometry(msg)


def read_streams(reader: LogReader, topics: dict[str, str], convention: str | None = None) -> LoggedStreams:
    """Deserialize the re-run's streams of ``reader`` into the paper's frames, in log-time order.

    Args:
        reader: the open log.
        topics: role → topic, from :func:`find_topics`.
        convention: ``ned_frd`` or ``enu_flu``; None infers it from the body frame id of the logged
            wrench (the AHRS may be in a frame of its own: ``ahrs_frame_id``).

    Raises:
        LogFileError: a message cannot be read as its topic's layout says.

    """
    types = reader.topic_types()
    classes = {topic: message_class(types[topic]) for topic in topics.values()}
    role_of = {topic: role for role, topic in topics.items()}
    stats = reader.summary.statistics
    if convention is None:
        body_topic = topics[CONTROLLER_WRENCH.name]
        first = next(iter(reader.iter_raw([body_topic])), None)
        frame_id = deserialize_message(first.data, classes[body_topic]).header.frame_id if first else ""
        convention = infer_convention(frame_id)
    try:
        conv = cv.FrameConvention(convention)
    except ValueError:
        raise LogFileError(f"unknown frame convention {convention!r} (use ned_frd or enu_flu)") from None
    streams = LoggedStreams(start_ns=int(stats.message_start_time) if stats else 0, convention=str(conv))
    for raw in reader.iter_raw(list(topics.values())):
        role = role_of[raw.topic]
        try:
            _read_one(streams, role, raw, deserialize_message(raw.data, classes[raw.topic]), conv)
        except cv.MessageError as exc:
            if role in (USBL_TDOA.name, USBL_ARRIVALS.name):  # the nodes count and skip these too
                streams.bad_messages += 1
                continue
            raise LogFileError(
                f"{reader.path}: {raw.topic} at {(raw.log_time_ns - streams.start_ns) * 1e-9:.3f} s: {exc}"
            ) from None
    return streams
