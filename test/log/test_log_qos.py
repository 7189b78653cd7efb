"""QoS ↔ rosbag2 offered_qos_profiles YAML, and rosbag2's adaptation rules."""

from __future__ import annotations

import pytest
import yaml
from rclpy.duration import Duration
from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    LivelinessPolicy,
    QoSProfile,
    ReliabilityPolicy,
    qos_profile_sensor_data,
)

from auv_homing_ros.errors import LogFileError
from auv_homing_ros.log.qos import (
    INFINITE_NS,
    adapt_offer_to_recorded_offers,
    adapt_request_to_offers,
    profiles_from_yaml,
    profiles_to_yaml,
    qos_to_dict,
)

ROSBAG2_KEYS = [
    "history",
    "depth",
    "reliability",
    "durability",
    "deadline",
    "lifespan",
    "liveliness",
    "liveliness_lease_duration",
    "avoid_ros_namespace_conventions",
]


def test_yaml_has_rosbag2_keys_policy_names_and_durations() -> None:
    profile = QoSProfile(
        depth=7,
        reliability=ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL,
        deadline=Duration(seconds=1, nanoseconds=5),
        liveliness=LivelinessPolicy.AUTOMATIC,
        liveliness_lease_duration=Duration(nanoseconds=INFINITE_NS),
    )
    node = yaml.safe_load(profiles_to_yaml([profile]))
    assert isinstance(node, list) and len(node) == 1
    entry = node[0]
    assert list(entry) == ROSBAG2_KEYS
    assert entry["history"] == "keep_last"
    assert entry["depth"] == 7
    assert entry["reliability"] == "best_effort"
    assert entry["durability"] == "transient_local"
    assert entry["liveliness"] == "automatic"
    assert entry["deadline"] == {"sec": 1, "nsec": 5}
    # RMW_DURATION_INFINITE as rosbag2 writes it.
    assert entry["liveliness_lease_duration"] == {"sec": 9223372036, "nsec": 854775807}
    assert entry["avoid_ros_namespace_conventions"] is False


@pytest.mark.parametrize(
    "profile",
    [
        QoSProfile(depth=10),
        qos_profile_sensor_data,
        QoSProfile(history=HistoryPolicy.KEEP_ALL, durability=DurabilityPolicy.TRANSIENT_LOCAL),
        QoSProfile(history=HistoryPolicy.UNKNOWN, depth=0, deadline=Duration(nanoseconds=INFINITE_NS)),
    ],
)
def test_round_trip(profile: QoSProfile) -> None:
    (back,) = profiles_from_yaml(profiles_to_yaml([profile]))
    assert qos_to_dict(back) == qos_to_dict(profile)


def test_empty_means_no_information() -> None:
    assert profiles_to_yaml([]) == ""
    assert profiles_from_yaml("") == []


def test_foxy_infinities_and_numeric_policies_are_read() -> None:
    text = yaml.safe_dump(
        [
            {
                "history": 1,
                "depth": 5,
                "reliability": 1,
                "durability": 2,
                "deadline": {"sec": 2147483647, "nsec": 4294967295},
                "lifespan": {"sec": 0, "nsec": 0},
                "liveliness": 1,
                "liveliness_lease_duration": {"sec": 2147483647, "nsec": 2147483647},
                "avoid_ros_namespace_conventions": False,
            }
        ]
    )
    (profile,) = profiles_from_yaml(text)
    assert profile.reliability == ReliabilityPolicy.RELIABLE
    assert profile.deadline.nanoseconds == INFINITE_NS
    assert profile.liveliness_lease_duration.nanoseconds == INFINITE_NS


@pytest.mark.parametrize("text", ["{not: a list}", "- history: sometimes\n  reliability: reliable", ": : :"])
def test_bad_yaml_is_a_log_file_error(text: str) -> None:
    with pytest.raises(LogFileError):
        profiles_from_yaml(text)


def test_request_adapts_to_all_offers() -> None:
    reliable = QoSProfile(depth=10)
    best_effort = qos_profile_sensor_data
    latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    assert adapt_request_to_offers([reliable], 50).reliability == ReliabilityPolicy.RELIABLE
    mixed = adapt_request_to_offers([reliable, best_effort], 50)
    assert mixed.reliability == ReliabilityPolicy.BEST_EFFORT
    assert mixed.depth == 50
    assert adapt_request_to_offers([latched], 5).durability == DurabilityPolicy.TRANSIENT_LOCAL
    assert adapt_request_to_offers([latched, reliable], 5).durability == DurabilityPolicy.VOLATILE


def test_offer_repeats_recorded_offers_when_they_agree() -> None:
    latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    offer = adapt_offer_to_recorded_offers([latched, latched])
    assert offer.durability == DurabilityPolicy.TRANSIENT_LOCAL
    assert offer.history == HistoryPolicy.KEEP_LAST
    disagree = adapt_offer_to_recorded_offers([latched, qos_profile_sensor_data])
    assert disagree.reliability == ReliabilityPolicy.RELIABLE
    assert disagree.durability == DurabilityPolicy.VOLATILE
    # Discovery reports history UNKNOWN / depth 0: the offer must still be a usable keep-last.
    (discovered,) = profiles_from_yaml(
        profiles_to_yaml(
            [QoSProfile(history=HistoryPolicy.UNKNOWN, depth=0, reliability=ReliabilityPolicy.UNKNOWN)]
        )
    )
    usable = adapt_offer_to_recorded_offers([discovered])
    assert usable.history == HistoryPolicy.KEEP_LAST and usable.depth > 0
    assert usable.reliability == ReliabilityPolicy.RELIABLE
