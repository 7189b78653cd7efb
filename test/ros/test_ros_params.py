"""The parameter helper on an in-process node: descriptors, start-time and runtime validation."""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from typing import Any

import pytest
from rcl_interfaces.msg import ParameterType
from rclpy.context import Context
from rclpy.node import Node
from rclpy.parameter import Parameter

from auv_homing_ros.ros.params import ParameterError, ParamSpec, declare_parameters, frame_convention_spec

pytestmark = pytest.mark.ros

SPECS = (
    ParamSpec("gain", 0.5, "a gain [1/s]", min=0.0, max=10.0),
    ParamSpec("count", 3, "a count [-]", min=1, max=5, read_only=True),
    ParamSpec("mode", "a", "a mode", choices=("a", "b")),
    ParamSpec("weights", [1.0, 2.0, 3.0], "weights [-]", min=0.0, length=3),
    ParamSpec("name", "x", "must not be empty", check=lambda v: None if v else "must not be empty"),
    frame_convention_spec(),
)


@pytest.fixture
def make_node(ros_context: Context) -> Iterator[Any]:
    nodes: list[Node] = []

    def make(overrides: Mapping[str, Any] | None = None) -> Node:
        node = Node(
            "param_test",
            context=ros_context,
            parameter_overrides=[Parameter(k, value=v) for k, v in (overrides or {}).items()],
        )
        nodes.append(node)
        return node

    yield make
    for n in nodes:
        n.destroy_node()


def test_descriptors_carry_description_range_and_read_only(make_node: Any) -> None:
    node = make_node()
    declare_parameters(node, SPECS)
    gain, count, mode, weights = node.describe_parameters(["gain", "count", "mode", "weights"])
    assert gain.description == "a gain [1/s]" and gain.type == ParameterType.PARAMETER_DOUBLE
    assert (gain.floating_point_range[0].from_value, gain.floating_point_range[0].to_value) == (0.0, 10.0)
    assert count.read_only and (count.integer_range[0].from_value, count.integer_range[0].to_value) == (1, 5)
    assert mode.additional_constraints == "one of: a, b"
    assert "exactly 3 elements" in weights.additional_constraints


def test_overrides_are_applied(make_node: Any) -> None:
    params = declare_parameters(make_node({"gain": 2.0, "mode": "b", "frame_convention": "enu_flu"}), SPECS)
    assert (params["gain"], params["mode"], params["frame_convention"]) == (2.0, "b", "enu_flu")


@pytest.mark.parametrize(
    ("overrides", "named", "why"),
    [
        ({"gain": 11.0}, "gain", "out of range"),
        ({"gain": 1}, "gain", "decimal point"),
        ({"count": 9}, "count", "out of range"),
        ({"mode": "c"}, "mode", "not one of"),
        ({"weights": [1.0, 2.0]}, "weights", "exactly 3"),
        ({"weights": [1.0, -2.0, 3.0]}, "weights", "below the minimum"),
        ({"name": ""}, "name", "must not be empty"),
        ({"frame_convention": "ned"}, "frame_convention", "not one of"),
        ({"gian": 1.0}, "gian", "unknown parameter"),
    ],
)
def test_invalid_start_value_names_the_parameter(
    make_node: Any, overrides: dict[str, Any], named: str, why: str
) -> None:
    with pytest.raises(ParameterError, match=why) as info:
        declare_parameters(make_node(overrides), SPECS)
    assert f"'{named}'" in str(info.value)


def test_runtime_changes_validated_then_applied(make_node: Any) -> None:
    node = make_node()
    params = declare_parameters(node, SPECS)
    seen: list[dict[str, Any]] = []
    params.on_change(lambda changed: seen.append(dict(changed)))
    bad = {
        "gain": (-1.0, "out of range"),
        "count": (2, "read-only"),
        "mode": ("z", "not one of"),
        "weights": ([1.0], "exactly 3"),
        "name": ("", "must not be empty"),
    }
    for name, (value, why) in bad.items():
        (result,) = node.set_parameters([Parameter(name, value=value)])
        assert not result.successful and why in result.reason, (name, result.reason)
    assert seen == [] and params["gain"] == 0.5
    (ok,) = node.set_parameters([Parameter("gain", value=4.0)])
    assert ok.successful
    assert seen == [{"gain": 4.0}] and params["gain"] == 4.0


@pytest.mark.parametrize("node", ["controller", "usbl_driver", "simulator"])
def test_shipped_parameter_file_states_the_node_defaults(node: str) -> None:
    """config/<node>.yaml documents every parameter with the value the node declares by default."""
    import importlib

    import yaml
    from ros_processes import CONFIG

    specs = importlib.import_module(f"auv_homing_ros.ros.{node}").PARAMETERS
    shipped = yaml.safe_load((CONFIG / f"{node}.yaml").read_text())[node]["ros__parameters"]
    shipped.pop("use_sim_time", None)  # rclpy's own parameter, not declared by the node
    declared = {s.name: s.default for s in specs}
    assert sorted(shipped) == sorted(declared)
    differ = {k: (shipped[k], declared[k]) for k in declared if shipped[k] != declared[k]}
    assert not differ, f"config/{node}.yaml (shipped, declared): {differ}"
