"""The topic registry: every topic a node of the package publishes or subscribes, declared once.

Each :class:`Topic` holds the name, the message type, the QoS profiles of its publishers and
subscribers (REP-2003: drivers publish reliable, consumers subscribe best effort; configuration and
state are latched), the nodes that publish and subscribe it and a one-line description
(``msg_docs/`` has a page per topic; a test checks both against each other and against the live
nodes). Nodes, recorder, player, re-run and tests take names, types and QoS from here.

Names without a leading ``/`` are relative: a node resolves them in its own namespace (so
``usbl/tdoa`` in namespace ``/auv1`` is ``/auv1/usbl/tdoa``). ``/clock`` and ``/diagnostics`` are
absolute, as ROS 2 conventions require.
"""

from __future__ import annotations

import builtins
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    QoSProfile,
    ReliabilityPolicy,
    qos_profile_sensor_data,
)

from auv_homing_ros.interfaces.msgtypes import message_class

__all__ = [
    "AHRS_IMU",
    "CLOCK",
    "CLOCK_PUB_QOS",
    "CLOCK_QOS",
    "CONTROLLER_STATE",
    "CONTROLLER_WRENCH",
    "DEFAULT_RECORD_TOPICS",
    "DIAGNOSTICS",
    "DVL_VELOCITY",
    "DVL_WATER_VELOCITY",
    "LATCHED_QOS",
    "PACKAGE_TOPICS",
    "PACKAGE_TYPES",
    "RELIABLE_QOS",
    "SENSOR_QOS",
    "SIM_GROUND_TRUTH",
    "TOPICS",
    "USBL_ARRIVALS",
    "USBL_DIRECTION",
    "USBL_GEOMETRY",
    "USBL_HANDLED",
    "USBL_LINES",
    "USBL_RANGE",
    "USBL_TDOA",
    "Topic",
    "resolve_topic",
    "spec_for",
]

#: Consumers of sensor and command streams: keep last 5, best effort, volatile.
SENSOR_QOS: QoSProfile = qos_profile_sensor_data
#: Drivers and command publishers: keep last 10, reliable, volatile (the rclpy default).
RELIABLE_QOS = QoSProfile(depth=10)
#: Configuration and state that late joiners must still get: keep last 1, reliable, transient local.
LATCHED_QOS = QoSProfile(
    depth=1,
    history=HistoryPolicy.KEEP_LAST,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
#: ``/clock`` as rclpy's time source subscribes to it: keep last 1, best effort.
CLOCK_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)
#: ``/clock`` publisher: keep last 1, reliable (matches the best-effort time source).
CLOCK_PUB_QOS = QoSProfile(depth=1)


@dataclass(frozen=True)
class Topic:
    """One topic of the package's interfaces."""

    name: str
    """Topic name, relative unless it starts with ``/``."""
    type: str
    """ROS 2 type name, ``pkg/msg/Type``."""
    publishers: tuple[str, ...]
    """Nodes of the package that publish it."""
    subscribers: tuple[str, ...]
    """Nodes of the package that subscribe to it."""
    description: str
    """What it carries, in one line."""
    pub_qos: QoSProfile = field(default_factory=lambda: RELIABLE_QOS)
    """QoS of its publishers."""
    sub_qos: QoSProfile = field(default_factory=lambda: SENSOR_QOS)
    """QoS of its subscribers (the recorder adapts to the publishers' offers instead)."""

    @property
    def transient_local(self) -> bool:
        """True if its publishers offer transient-local durability (latched)."""
        return self.pub_qos.durability == DurabilityPolicy.TRANSIENT_LOCAL

    @property
    def fqn(self) -> str:
        """The fully qualified name in the root namespace (``/usbl/tdoa``)."""
        return resolve_topic(self.name)

    @property
    def msg_class(self) -> builtins.type[Any]:
        """The generated Python class of :attr:`type`."""
        return message_class(self.type)

    def create_publisher(self, node: Any) -> Any:
        """A publisher of this topic on ``node`` (its type, name and publisher QoS)."""
        return node.create_publisher(self.msg_class, self.name, self.pub_qos)

    def create_subscription(
        self, node: Any, callback: Callable[[Any], None], depth: int | None = None
    ) -> Any:
        """A subscription to this topic on ``node`` (its type, name and subscriber QoS).

        ``depth`` replaces the QoS history depth: a reader that must see every sample, also those
        that arrive together after its process was stopped, keeps more than the profile's.
        """
        qos = self.sub_qos
        if depth is not None:
            qos = QoSProfile(
                history=qos.history, depth=depth, reliability=qos.reliability, durability=qos.durability
            )
        return node.create_subscription(self.msg_class, self.name, callback, qos)


_STREAM = "recorder"  # every topic is recorded by default
USBL_ARRIVALS = Topic(
    "usbl/arrivals", "std_msgs/msg/Float64MultiArray", ("simulator",), ("usbl_driver", _STREAM),
    "one ping: the arrival time at each hydrophone [s] (NaN: not detected)",
)  # fmt: skip
USBL_LINES = Topic(
    "usbl/lines", "std_msgs/msg/String", ("simulator",), ("usbl_driver", _STREAM),
    "a USBL's own text lines (PING, ANGLES, USBLANGLES, FIX; msg_docs/udp_line_protocol.md)",
)  # fmt: skip
USBL_TDOA = Topic(
    "usbl/tdoa", "std_msgs/msg/Float64MultiArray", ("usbl_driver",), ("controller", _STREAM),
    "one accepted ping's TDOAs in the paper's pair order (1,2), (1,3), ..., (N-1,N) [s], stamped",
)  # fmt: skip
USBL_DIRECTION = Topic(
    "usbl/direction", "geometry_msgs/msg/Vector3Stamped", ("usbl_driver",), ("controller", _STREAM),
    "one accepted ping's unit direction to the pinger (array fit, body frame; or a device's fix, its frame)",
)  # fmt: skip
USBL_GEOMETRY = Topic(
    "usbl/geometry", "std_msgs/msg/String", ("usbl_driver",), ("controller", _STREAM),
    "the driver's array geometry, sound speed, pair order and fingerprint (JSON, latched)",
    pub_qos=LATCHED_QOS, sub_qos=LATCHED_QOS,
)  # fmt: skip
USBL_RANGE = Topic(
    "usbl/range", "sensor_msgs/msg/Range", ("simulator", "usbl_driver"), ("controller", _STREAM),
    "optional range from the array centre to the pinger [m] (a transponder's two-way travel time)",
)  # fmt: skip
USBL_HANDLED = Topic(
    "usbl/handled", "std_msgs/msg/Empty", ("usbl_driver",), ("simulator", _STREAM),
    "one message per input the driver has handled, accepted or refused, after its outputs "
    "(answer_inputs: the lockstep SIL's handshake)",
    pub_qos=RELIABLE_QOS, sub_qos=RELIABLE_QOS,
)  # fmt: skip
DVL_VELOCITY = Topic(
    "dvl/velocity", "geometry_msgs/msg/TwistWithCovarianceStamped", ("simulator",), ("controller", _STREAM),
    "DVL bottom track: velocity over ground v, body frame [m/s]",
)  # fmt: skip
DVL_WATER_VELOCITY = Topic(
    "dvl/water_velocity", "geometry_msgs/msg/TwistWithCovarianceStamped", ("simulator",),
    ("controller", _STREAM), "DVL water track: velocity through the water v_r, body frame [m/s]",
)  # fmt: skip
AHRS_IMU = Topic(
    "ahrs/imu", "sensor_msgs/msg/Imu", ("simulator",), ("controller", _STREAM),
    "AHRS attitude quaternion and angular velocity, body frame",
)  # fmt: skip
CONTROLLER_WRENCH = Topic(
    "controller/wrench", "geometry_msgs/msg/WrenchStamped", ("controller",), ("simulator", _STREAM),
    "the command: force.x = tau_u [N], torque.y = tau_q, torque.z = tau_r [N m], body frame",
)  # fmt: skip
CONTROLLER_STATE = Topic(
    "controller/state", "std_msgs/msg/String", ("controller",), ("simulator", _STREAM),
    "the homing state word (waiting, homing, degraded, safe, arrived, disabled; latched)",
    pub_qos=LATCHED_QOS, sub_qos=LATCHED_QOS,
)  # fmt: skip
SIM_GROUND_TRUTH = Topic(
    "sim/ground_truth", "nav_msgs/msg/Odometry", ("simulator",), (_STREAM,),
    "the simulated vehicle's true pose and twist",
)  # fmt: skip
CLOCK = Topic(
    "/clock", "rosgraph_msgs/msg/Clock", ("simulator",), ("controller", "usbl_driver", _STREAM),
    "simulation time (subscribed by the rclpy time source of every node with use_sim_time)",
    pub_qos=CLOCK_PUB_QOS, sub_qos=CLOCK_QOS,
)  # fmt: skip
DIAGNOSTICS = Topic(
    "/diagnostics", "diagnostic_msgs/msg/DiagnosticArray", ("controller", "usbl_driver", "simulator"),
    (_STREAM,), "every node's health: stale inputs, rejected data, counters, arrival",
    sub_qos=RELIABLE_QOS,
)  # fmt: skip

#: Every topic of the package's interfaces, in ``msg_docs/README.md`` order.
PACKAGE_TOPICS: tuple[Topic, ...] = (
    USBL_ARRIVALS,
    USBL_LINES,
    USBL_TDOA,
    USBL_DIRECTION,
    USBL_GEOMETRY,
    USBL_RANGE,
    USBL_HANDLED,
    DVL_VELOCITY,
    DVL_WATER_VELOCITY,
    AHRS_IMU,
    CONTROLLER_WRENCH,
    CONTROLLER_STATE,
    SIM_GROUND_TRUTH,
    CLOCK,
    DIAGNOSTICS,
)
#: The topics by name.
TOPICS: dict[str, Topic] = {t.name: t for t in PACKAGE_TOPICS}

#: The recorder's default topic list: every topic of the registry.
DEFAULT_RECORD_TOPICS: tuple[str, ...] = tuple(t.name for t in PACKAGE_TOPICS)

#: Message types used by the package, each once, in :data:`PACKAGE_TOPICS` order.
PACKAGE_TYPES: tuple[str, ...] = tuple(dict.fromkeys(t.type for t in PACKAGE_TOPICS))


def resolve_topic(name: str, namespace: str = "/") -> str:
    """Fully qualified name of ``name`` in ``namespace`` (``usbl/tdoa`` in ``/auv1`` → ``/auv1/usbl/tdoa``).

    Absolute names (leading ``/``) are returned unchanged; ``~`` (private) names are not supported
    here because they need the node name.
    """
    if name.startswith("/"):
        return name
    ns = namespace.rstrip("/")
    return f"{ns}/{name}"


def spec_for(topic: str) -> Topic | None:
    """Return the :class:`Topic` whose (relative or absolute) name ends ``topic``, if any.

    ``/auv1/usbl/tdoa`` and ``usbl/tdoa`` both match ``usbl/tdoa``; used to find a recorded
    topic's role whatever namespace the vehicle ran in.
    """
    stripped = topic.lstrip("/")
    for spec in PACKAGE_TOPICS:
        own = spec.name.lstrip("/")
        if stripped == own or (not spec.name.startswith("/") and stripped.endswith("/" + own)):
            return spec
    return None
