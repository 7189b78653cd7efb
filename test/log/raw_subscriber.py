"""Test helper process: subscribes raw to topics, then prints what it received as one JSON line.

Each entry is ``[topic, hex bytes, receive time ns, source time ns]``: the middleware's reception
timestamp, and the DDS source timestamp the publisher's middleware set when it wrote the sample (so
the sender's timing, free of this process's scheduling).
Exits after ``--expect`` messages, or ``--idle`` seconds without one once the first arrived, or
``--timeout`` seconds in all.
"""

from __future__ import annotations

import argparse
import importlib
import json
import sys
import time
from collections.abc import Callable
from typing import Any

import rclpy
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.utilities import try_shutdown


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("--topic", action="append", required=True, help="TOPIC=pkg/msg/Type")
    parser.add_argument("--expect", type=int, required=True)
    parser.add_argument("--idle", type=float, default=5.0)
    parser.add_argument("--timeout", type=float, default=120.0)
    args = parser.parse_args()
    rclpy.init()
    node = Node("test_raw_subscriber")
    received: list[list[object]] = []

    def make_callback(topic: str) -> Callable[..., None]:  # (data, info): rclpy passes the message info
        def callback(data: bytes, info: dict[str, Any]) -> None:
            received.append([topic, data.hex(), info["received_timestamp"], info["source_timestamp"]])

        return callback

    qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
    for item in args.topic:
        topic, type_name = item.split("=")
        package, namespace, name = type_name.split("/")
        cls = getattr(importlib.import_module(f"{package}.{namespace}"), name)
        node.create_subscription(cls, topic, make_callback(topic), qos, raw=True)
    print("READY", file=sys.stderr, flush=True)
    start = time.monotonic()
    seen, last = 0, None
    try:
        while len(received) < args.expect and time.monotonic() - start < args.timeout:
            rclpy.spin_once(node, timeout_sec=0.05)
            if len(received) != seen:
                seen, last = len(received), time.monotonic()
            elif last is not None and time.monotonic() - last > args.idle:
                break
    finally:
        print(json.dumps(received), flush=True)
        node.destroy_node()
        try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
