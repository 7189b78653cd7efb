"""The ``recorder`` node: records the package's topics to a rosbag2-compatible MCAP file.

It polls the ROS graph for publishers of each configured topic; once a topic has one, it takes the
topic's type and its publishers' actual QoS (``get_publishers_info_by_topic``), declares the MCAP
channel (schema, ``offered_qos_profiles``, ``topic_type_hash``) and subscribes with ``raw=True``
and a QoS compatible with every publisher (rosbag2's rule). The CDR bytes are written unchanged;
``log_time`` is the receive time (the middleware's reception timestamp, or the node clock under
``use_sim_time``), ``publish_time`` the publisher's source timestamp.

Under ``use_sim_time`` a message received before the first ``/clock`` has no time yet, and many
arrive at the first clock's time: of all those, the latest of each topic (a latched state, the last
report, or what replaced it at that time) is kept and written at the first clock's time once the
clock has moved on; the older ones are counted and dropped, so the log starts with one message per
topic.

The file is flushed every ``flush_period`` seconds (steady clock, so it never stalls with sim
time): a SIGKILL loses at most that much. SIGINT and SIGTERM finish the file (summary, footer),
after the messages already received are written (the exit path drains the subscriptions).
It publishes nothing of its own.

Parameters (settings registry, ``settings/catalogue_nodes.py``): ``output``, ``topics`` (empty: every
topic of the topic registry), ``flush_period`` (s), ``discovery_period`` (s), ``queue_depth``,
``compression``, ``chunk_size`` (bytes); all read-only.
"""

from __future__ import annotations

import functools
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from rclpy.clock import Clock
from rclpy.clock_type import ClockType
from rclpy.node import Node

from auv_homing_ros.interfaces.msgtypes import UnknownMessageTypeError, message_class
from auv_homing_ros.interfaces.topics import CLOCK, DEFAULT_RECORD_TOPICS
from auv_homing_ros.log.qos import adapt_request_to_offers, profiles_to_yaml
from auv_homing_ros.log.writer import McapLogWriter
from auv_homing_ros.ros import stop
from auv_homing_ros.ros.params import declare_parameters
from auv_homing_ros.ros.process import run_node


def default_output_name() -> str:
    """``auv_homing_YYYYmmdd-HHMMSS.mcap`` (local time), the default output file."""
    return time.strftime("auv_homing_%Y%m%d-%H%M%S.mcap")


class Recorder(Node):
    """Records topics to MCAP; see the module docstring. Call :meth:`close` to finish the file."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("recorder", **kwargs)
        p = declare_parameters(self)
        output, topics = p["output"], p["topics"] or list(DEFAULT_RECORD_TOPICS)
        flush_period, discovery_period = p["flush_period"], p["discovery_period"]
        self._depth = int(p["queue_depth"])
        compression, chunk_size = p["compression"], p["chunk_size"]
        self.output = Path(output or default_output_name())
        self._writer = McapLogWriter(self.output, compression=str(compression), chunk_size=int(chunk_size))
        self._use_sim_time = bool(self.get_parameter("use_sim_time").value)
        # Resolved name -> configured name, for topics not subscribed yet.
        self._pending: dict[str, str] = {self.resolve_topic_name(t): t for t in topics}
        self._skipped: set[str] = set()
        self._raw_subscriptions: dict[str, Any] = {}
        self._closed = False
        self._clock_started = not self._use_sim_time
        # Until the clock passes its first time: topic -> latest (data, source stamp, sequence).
        self._held: dict[str, tuple[bytes, int, int]] = {}
        self._first_ns: int | None = None  # the first /clock's time, while the held ones wait
        self._dropped_before_clock = 0
        if self._use_sim_time:  # created before the topics' subscriptions, so its callback comes first
            self._first_clock = self.create_subscription(
                CLOCK.msg_class, CLOCK.name, self._on_clock, CLOCK.sub_qos, raw=True
            )
        self._received = 0
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._discover()
        self.create_timer(float(discovery_period), self._discover, clock=steady)
        self.create_timer(float(flush_period), self._flush, clock=steady)
        self.get_logger().info(
            f"recording to {self.output} (flush every {flush_period:g} s); waiting for publishers on "
            + ", ".join(sorted(self._pending))
        )

    @property
    def handled(self) -> int:
        """Messages received so far (the exit path drains until this stops growing)."""
        return self._received

    @property
    def message_counts(self) -> dict[str, int]:
        """Messages written so far per topic."""
        return self._writer.message_counts

    def _discover(self) -> None:
        for topic in list(self._pending):
            infos = self.get_publishers_info_by_topic(topic)
            if not infos:
                continue
            types = sorted({info.topic_type for info in infos})
            type_name = types[0]
            if len(types) > 1:
                self.get_logger().warning(
                    f"{topic} is published with several types {types}; recording {type_name}"
                )
            try:
                cls = message_class(type_name)
                offers = [info.qos_profile for info in infos if info.topic_type == type_name]
                self._writer.add_topic(topic, type_name, offered_qos_profiles=profiles_to_yaml(offers))
            except UnknownMessageTypeError as exc:
                if topic not in self._skipped:
                    self._skipped.add(topic)
                    self.get_logger().error(f"not recording {topic}: {exc}")
                continue
            qos = adapt_request_to_offers(offers, self._depth)
            # The callback takes (data, info): rclpy then hands the rmw message info along.
            self._raw_subscriptions[topic] = self.create_subscription(
                cls, topic, functools.partial(self._on_message, topic), qos, raw=True
            )
            del self._pending[topic]
            self.get_logger().info(f"recording {topic} [{type_name}] from {len(offers)} publisher(s)")

    def _on_clock(self, data: bytes) -> None:
        """/clock: its first time starts the log; once it moves on, the held messages are written."""
        if self._closed:
            return
        now = self.get_clock().now().nanoseconds  # the time source took the clock message already
        if not self._clock_started:
            self._clock_started, self._first_ns = True, now
        elif self._first_ns is not None and now > self._first_ns:
            self._release_held()

    def _release_held(self) -> None:
        """Write the held messages at the first clock's time (0 when no clock came)."""
        at = self._first_ns or 0
        self._clock_started, self._first_ns = True, None
        for topic, (data, source, sequence) in self._held.items():
            self._writer.write(topic, data, at, source or at, sequence)
        self._held.clear()

    def _hold(self, topic: str, data: bytes, source: int, sequence: int) -> None:
        if self._held.pop(topic, None) is not None:
            self._dropped_before_clock += 1
        self._held[topic] = (data, source, sequence)

    def _on_message(self, topic: str, data: bytes, info: dict[str, Any]) -> None:
        self._received += 1
        if self._closed:
            return
        source = int(info.get("source_timestamp") or 0) if isinstance(info, dict) else 0
        sequence = int(info.get("publication_sequence_number") or 0) if isinstance(info, dict) else 0
        if not self._clock_started:
            self._hold(topic, data, source, sequence)
            return
        received = info.get("received_timestamp") if isinstance(info, dict) else None
        if self._use_sim_time or not received:
            received = self.get_clock().now().nanoseconds
        if self._first_ns is not None:  # the clock has not moved on from its first time yet
            if received <= self._first_ns:
                self._hold(topic, data, source, sequence)
                return
            self._release_held()
        self._writer.write(topic, data, int(received), source or int(received), sequence)

    def _flush(self) -> None:
        if not self._closed:
            self._writer.flush()

    def before_exit(self) -> None:
        """Finish the file; a second signal meanwhile does not cut the summary being written."""
        with stop.protected():
            self.close()

    def close(self) -> None:
        """Finish the MCAP file (summary, footer); later messages are dropped."""
        if self._closed:
            return
        if self._held or self._first_ns is not None:  # the clock never moved on (or never came)
            self._release_held()
        self._closed = True
        self._writer.close()
        counts = self._writer.message_counts
        text = f"wrote {sum(counts.values())} messages to {self.output}: " + ", ".join(
            f"{t} {n}" for t, n in sorted(counts.items())
        )
        if self._dropped_before_clock:
            text += (
                f"; {self._dropped_before_clock} received before or at the first /clock's time not "
                "recorded (only the latest of each topic is written, at that time)"
            )
        if self.context.ok():
            self.get_logger().info(text)
        else:  # after a signal the context is shut down and /rosout can no longer be published
            print(f"[recorder] {text}", file=sys.stderr)


def main(args: Sequence[str] | None = None) -> int:
    """Entry point of the ``recorder`` console script (``ros2 run auv_homing_ros recorder``)."""
    return run_node(Recorder, args)


if __name__ == "__main__":
    sys.exit(main())
