"""usbl_driver: a USBL's pings or fixes → ``usbl/direction`` (and ``usbl/tdoa`` for arrival times).

Device (parameter ``device``, ``msg_docs/udp_line_protocol.md``):

- ``arrivals``: one arrival time per hydrophone of the array (``PING`` lines, or ``usbl/arrivals``
  messages). Each ping goes through the package's one ping check and robust fit
  (:func:`~auv_homing_ros.supervision.ping_check.check_arrivals`): a missing hydrophone drops its
  pairs while 4 non-coplanar receivers remain, a pair beyond its own baseline is dropped as an
  outlier, a value beyond the longest baseline rejects the ping. Output: ``usbl/tdoa`` (Δ_eq = −H_R
  d / Vp over all M pairs, paper order) and ``usbl/direction`` (the fitted d, body frame);
- ``angles``: a commercial USBL's bearing and elevation in its own axes (``ANGLES`` lines,
  Evologics ``USBLANGLES`` sentences); ``position``: its x, y, z fix (``FIX`` lines). Output:
  ``usbl/direction`` in ``usbl_frame_id`` (and ``usbl/range`` for a position fix).

Input (parameter ``input``): ``topic`` (``usbl/arrivals`` messages and ``usbl/lines`` text lines,
sensor-data QoS) or ``udp`` (lines on ``udp_address``:``udp_port``, one or more per datagram).

Stamps. Every output is stamped with the device's own time of the measurement (the line's stamp,
the Evologics measurement time, the stamp a ``usbl/arrivals`` message carries); ``usbl/tdoa`` has
no header and carries it in two padding values (``msg_docs/usbl_tdoa.md``). Only a message without
a stamp is stamped with the node's clock at receipt. Also ``usbl/geometry`` (latched JSON:
receivers, offset, sound speed, pair order, fingerprint) and ``/diagnostics`` (with the UDP input:
datagrams read and those the kernel dropped because the receive buffer was full, WARN when that
count grows).

A bad line, message or ping never stops the node: it is counted by reason (line format:
``devices/usbl_lines.py``; ping: ``supervision/ping_check.py``), warned about at most once per
``warn_period`` and reported on ``/diagnostics``; nothing is published for it. With
``answer_inputs`` every input message (accepted or refused) is followed by one ``usbl/handled``
(the lockstep SIL's handshake).

Managed node (:mod:`auv_homing_ros.ros.managed`): ``configure`` loads the array, publishes
``usbl/geometry`` and opens the input (subscriptions or socket); ``activate`` lets pings through;
while not active pings are dropped unread (not counted); ``cleanup`` closes the input.
``autostart`` (default true) configures and activates at start.
"""

from __future__ import annotations

import socket
import sys
import threading
from collections.abc import Callable, Mapping, Sequence
from typing import Any

from std_msgs.msg import Empty, Float64MultiArray, String

from auv_homing_ros.devices.usbl_lines import split_datagram
from auv_homing_ros.errors import ConfigError
from auv_homing_ros.interfaces import conversions as conv
from auv_homing_ros.interfaces import topics
from auv_homing_ros.ros.managed import ManagedNode
from auv_homing_ros.ros.params import StatusReport, parameter_error
from auv_homing_ros.ros.process import run_node
from auv_homing_ros.ros.udp_counters import COUNTER_MODULUS, UdpCounters, udp_counters
from auv_homing_ros.ros.usbl_intake import (
    BAD_MESSAGE,
    CHECK_NAMES,
    REJECT_REASONS,
    Fix,
    PingIntake,
    Refusal,
    check_params,
)
from auv_homing_ros.settings.files import config_dir, load_array_file, preset_file

__all__ = [
    "BAD_MESSAGE",
    "REJECT_REASONS",
    "PingIntake",
    "Refusal",
    "UdpLineReceiver",
    "UsblDriver",
    "check_params",
    "main",
]


class UdpLineReceiver:
    """Receive datagrams on a background thread and hand each to ``on_datagram`` (in that thread).

    The thread calls the handler itself (no guard condition: the ``EventsExecutor`` has none); the
    handler takes the node's lock, and publishing from a thread is safe.
    """

    def __init__(self, address: str, port: int, on_datagram: Callable[[bytes], None]) -> None:
        info = socket.getaddrinfo(address, port, type=socket.SOCK_DGRAM, flags=socket.AI_NUMERICHOST)[0]
        self._sock = socket.socket(info[0], socket.SOCK_DGRAM)
        try:
            self._sock.bind(info[4])
        except OSError:
            self._sock.close()
            raise
        self._sock.settimeout(0.2)
        self.endpoint: tuple[str, int] = self._sock.getsockname()[:2]
        self.datagrams = 0
        """Datagrams read from the socket since it was opened."""
        self._on_datagram = on_datagram
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="usbl_udp", daemon=True)
        self._thread.start()

    def _run(self) -> None:
        while not self._stop.is_set():
            try:
                data = self._sock.recv(65535)
            except TimeoutError:
                continue
            except OSError:
                if self._stop.is_set():
                    break
                continue
            if not self._stop.is_set():
                self.datagrams += 1
                self._on_datagram(data)

    def counters(self) -> UdpCounters | None:
        """The kernel's counters of the socket (drops, queued bytes); None where it does not show them."""
        return None if self._stop.is_set() else udp_counters(self._sock)

    def close(self) -> None:
        """Stop the thread and close the socket (idempotent)."""
        if self._stop.is_set():
            return
        self._stop.set()
        self._thread.join(timeout=2.0)
        self._sock.close()


class UsblDriver(ManagedNode):
    """The USBL driver node (see the module docstring)."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("usbl_driver", **kwargs)
        self._lock = threading.Lock()  # the UDP thread and the executor share the checker
        self._udp: UdpLineReceiver | None = None

    def declared(self) -> None:
        """Runtime ping-check changes apply once configured."""
        self.params.on_change(self._on_parameters)

    def configure(self) -> None:
        """Array, device, ping check, the output publishers and the input."""
        p = self.params
        try:
            path = preset_file(p["array"], config_dir() / "arrays")
            array = load_array_file(path, p["sound_speed"])
        except ConfigError as exc:
            raise parameter_error(self, "array", exc) from exc
        self.frames = conv.Frames.create(p["frame_convention"], body_frame_id=p["body_frame_id"])
        self.device = str(p["device"])
        self.usbl_frame_id = str(p["usbl_frame_id"]) or self.frames.body_frame_id
        self.intake = PingIntake(array, check_params(p.values), self.device)
        self.intake.checker.warm_up()  # the first ping must not wait for numba
        self._last_direction_norm = float("nan")
        self._last_stamp = float("nan")
        self._receipt_stamps = 0
        self._rejected_at_last_report = 0
        self._drops_at_last_report: int | None = None

        self._geometry_pub = topics.USBL_GEOMETRY.create_publisher(self)
        self._tdoa_pub = topics.USBL_TDOA.create_publisher(self)
        self._direction_pub = topics.USBL_DIRECTION.create_publisher(self)
        self._range_pub = topics.USBL_RANGE.create_publisher(self)
        self._handled_pub = topics.USBL_HANDLED.create_publisher(self) if p["answer_inputs"] else None
        self._geometry_pub.publish(conv.build_geometry(array, p["array"]))

        if p["input"] == "udp":
            if p["executor"] == "events":
                raise parameter_error(
                    self,
                    "executor",
                    "'events' cannot serve input 'udp' (it aborted at shutdown with the "
                    "receiving thread); use 'single'",
                )
            try:
                self._udp = UdpLineReceiver(p["udp_address"], p["udp_port"], self._on_datagram)
            except OSError as exc:
                raise parameter_error(
                    self, "udp_port", f"cannot bind UDP {p['udp_address']}:{p['udp_port']}: {exc}"
                ) from exc
            source = f"UDP {self._udp.endpoint[0]}:{self._udp.endpoint[1]}"
        else:
            topics.USBL_ARRIVALS.create_subscription(self, self._on_arrivals)
            topics.USBL_LINES.create_subscription(self, self._on_lines)
            source = (
                f"topic {self.resolve_topic_name(topics.USBL_ARRIVALS.name)}"
                if self.device == "arrivals"
                else f"topic {self.resolve_topic_name(topics.USBL_LINES.name)}"
            )
        self._source = source
        self.get_logger().info(
            f"array {p['array']!r}: {array.n_receivers} hydrophones, {array.n_pairs} pairs, "
            f"Vp {array.sound_speed:g} m/s, fingerprint {array.fingerprint()}; device {self.device!r}, "
            f"pings from {source}"
        )

    def cleanup(self) -> None:
        """Close the UDP input."""
        if self._udp is not None:
            self._udp.close()
            self._udp = None

    # ---------------------------------------------------------------------------------------------
    def _on_parameters(self, changed: Mapping[str, Any]) -> None:
        if changed.keys() & CHECK_NAMES and self.label in ("inactive", "active"):
            with self._lock:
                self.intake.checker.params = check_params(self.params.values)

    def _on_arrivals(self, msg: Float64MultiArray) -> None:
        if not self.active:
            return
        with self._lock:
            self._handle(self.intake.fix_from_message(msg))
            self._answer()

    def _on_lines(self, msg: String) -> None:
        self._on_datagram(conv.parse_lines(msg))

    def _on_datagram(self, data: bytes) -> None:
        if not self.active:
            return
        with self._lock:
            for line in split_datagram(data):
                self._handle(self.intake.fix_from_line(line))
            self._answer()

    def _answer(self) -> None:
        """``usbl/handled`` (``answer_inputs``): this input's outputs are sent (msg_docs/usbl_handled.md)."""
        if self._handled_pub is not None:
            self._handled_pub.publish(Empty())

    def _handle(self, result: Fix | Refusal) -> None:
        """Publish an accepted fix with the device's stamp, or warn why it was refused."""
        if isinstance(result, Fix):
            stamp = result.stamp
            if stamp is None:
                stamp = self.get_clock().now().nanoseconds * 1e-9
                self._receipt_stamps += 1
            self._last_stamp = stamp
            if result.fit is not None:
                self._tdoa_pub.publish(conv.build_tdoa(result.fit.tdoa_equivalent, stamp))
                self._direction_pub.publish(conv.build_direction(result.direction, stamp, self.frames))
                self._last_direction_norm = result.fit.direction_norm
                return
            self._direction_pub.publish(
                conv.build_direction(result.direction, stamp, self.frames, self.usbl_frame_id)
            )
            if result.range_m is not None:
                self._range_pub.publish(
                    conv.build_range(result.range_m, stamp, self.frames, frame_id=self.usbl_frame_id)
                )
            return
        self.get_logger().warning(
            f"rejected a ping ({result.reason}): {result.detail} "
            f"[{self.intake.rejected_total} rejected, {self.intake.accepted} accepted so far]",
            throttle_duration_sec=float(self.params["warn_period"]),
        )

    def reports(self) -> Sequence[StatusReport]:
        """The ping counters."""
        with self._lock:
            return self._status()

    def _status(self) -> Sequence[StatusReport]:
        intake, array = self.intake, self.intake.array
        total = intake.rejected_total
        new_rejections = total - self._rejected_at_last_report
        self._rejected_at_last_report = total
        udp, new_drops = self._udp_values()
        if new_drops:
            level, message = (
                conv.DiagnosticLevel.WARN,
                f"{new_drops} datagram(s) dropped by the kernel since last report (receive buffer full: "
                "pings arrive faster than the driver handles them)",
            )
        elif new_rejections:
            last = intake.last_rejection
            detail = f"{last.reason}: {last.detail}" if last else ""
            level, message = (
                conv.DiagnosticLevel.WARN,
                f"{new_rejections} ping(s) rejected since last report ({detail})",
            )
        elif intake.accepted == 0:
            level, message = conv.DiagnosticLevel.OK, f"no ping received yet from {self._source}"
        else:
            level, message = conv.DiagnosticLevel.OK, f"{intake.accepted} pings accepted"
        values: dict[str, object] = {
            "input": self._source,
            "device": self.device,
            "last_stamp": self._last_stamp,
            "stamped_on_receipt": self._receipt_stamps,
            "array": self.params["array"],
            "fingerprint": array.fingerprint(),
            "n_receivers": array.n_receivers,
            "n_pairs": array.n_pairs,
            "sound_speed": array.sound_speed,
            "tdoa_tolerance": intake.checker.params.tdoa_tolerance,
            "pings_accepted": intake.accepted,
            "rejected_total": total,
            **{f"rejected_{r}": n for r, n in intake.rejected().items()},
            "outlier_pairs": intake.checker.outlier_pairs,
            "missing_receivers": intake.checker.missing_receivers,
            "last_direction_norm": self._last_direction_norm,
        }
        values.update(udp)
        return [StatusReport(level, "pings", message, values)]

    def _udp_values(self) -> tuple[dict[str, object], int]:
        """``(values, new drops)``: the UDP endpoint, datagrams read, the kernel's drop counter.

        Empty for the topic input; new drops: those since the previous report.
        """
        if self._udp is None:
            return {}, 0
        values: dict[str, object] = {
            "udp_address": self._udp.endpoint[0],
            "udp_port": self._udp.endpoint[1],
            "udp_datagrams": self._udp.datagrams,
        }
        counters = self._udp.counters()
        if counters is None:
            values["udp_kernel_drops"] = "unavailable"
            return values, 0
        last, self._drops_at_last_report = self._drops_at_last_report, counters.drops
        new = (counters.drops - (last or 0)) % COUNTER_MODULUS
        values.update(
            {
                "udp_kernel_drops": counters.drops,
                "udp_new_drops": new,
                "udp_receive_queue_bytes": counters.queued_bytes,
            }
        )
        return values, new

    def destroy_node(self) -> None:
        """Close the UDP socket and its thread, then destroy the node."""
        self.cleanup()
        super().destroy_node()


def main(args: Sequence[str] | None = None) -> int:
    """Entry point of the ``usbl_driver`` executable."""
    return run_node(UsblDriver, args)


if __name__ == "__main__":
    sys.exit(main())
