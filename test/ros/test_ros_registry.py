"""The registries against live node processes: topics in the ROS graph, parameter defaults, messages."""

from __future__ import annotations

import re
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from rclpy._rclpy_pybind11 import NodeNameNonExistentError
from ros_processes import CONFIG, NodeProcess, ProcessLauncher, RosProbe

from auv_homing_ros.interfaces.topics import PACKAGE_TOPICS
from auv_homing_ros.settings.registry import node_settings, setting
from auv_homing_ros.settings.setting import problem

pytestmark = pytest.mark.ros

NODES = ("controller", "usbl_driver", "simulator", "recorder")
#: Topics every rclpy node has, which are not the package's (and the lifecycle nodes' own).
_ROS_OWN = ("/rosout", "/parameter_events", "/controller/transition_event", "/usbl_driver/transition_event")


def _graph(
    probe: RosProbe, node: str, namespace: str = "/"
) -> tuple[set[tuple[str, str]], set[tuple[str, str]]]:
    """(publications, subscriptions) of a live node as ``{(topic, type)}``, without rclpy's own topics."""
    g = probe.node

    def keep(found: list[tuple[str, list[str]]]) -> set[tuple[str, str]]:
        return {(name, t) for name, types in found for t in types if name not in _ROS_OWN}

    try:
        return (
            keep(g.get_publisher_names_and_types_by_node(node, namespace)),
            keep(g.get_subscriber_names_and_types_by_node(node, namespace)),
        )
    except NodeNameNonExistentError:  # not discovered yet
        return set(), set()


def _expected(node: str) -> tuple[set[tuple[str, str]], set[tuple[str, str]]]:
    pubs = {(t.fqn, t.type) for t in PACKAGE_TOPICS if node in t.publishers}
    subs = {(t.fqn, t.type) for t in PACKAGE_TOPICS if node in t.subscribers}
    return pubs, subs


def test_live_nodes_publish_and_subscribe_what_the_topic_registry_says(
    launcher: ProcessLauncher, probe: RosProbe, tmp_path: Path
) -> None:
    """The four nodes in a SIL set-up (use_sim_time, the simulator with usbl/range): each node's
    publishers and subscriptions in the ROS graph are the registry's, no more, no fewer."""
    sim_time = {"use_sim_time": True}
    launcher.start("recorder", params={**sim_time, "output": str(tmp_path / "graph.mcap")})
    launcher.start("usbl_driver", CONFIG / "usbl_driver.yaml", params={**sim_time, "answer_inputs": True})
    launcher.start("controller", CONFIG / "controller.yaml", params=sim_time)
    simulator = launcher.start("simulator", CONFIG / "simulator.yaml", params={"publish_range": True})
    simulator.wait_for_line("starting the simulation", timeout=120.0)
    want = {node: _expected(node) for node in NODES}
    assert probe.spin_until(lambda: all(_graph(probe, n) == want[n] for n in NODES), timeout=60.0), {
        n: {"extra": tuple(a - b for a, b in zip(_graph(probe, n), want[n], strict=True)),
            "missing": tuple(b - a for a, b in zip(_graph(probe, n), want[n], strict=True))}
        for n in NODES
    }  # fmt: skip


def _get(probe: RosProbe, node: str, names: list[str]) -> list[Any]:
    """get_parameters, asked again when a request goes unanswered (a reply sent before the service
    matched the client's reader is lost)."""
    for attempt in range(3):
        try:
            return probe.get_parameters(node, names, timeout=10.0)
        except AssertionError:
            if attempt == 2:
                raise
    raise AssertionError("unreachable")


def _declared(probe: RosProbe, node: str, names: list[str]) -> dict[str, Any]:
    return dict(zip(names, _get(probe, node, names), strict=True))


@pytest.fixture(scope="module")
def default_nodes(
    module_launcher: ProcessLauncher, tmp_path_factory: pytest.TempPathFactory
) -> Iterator[str]:
    """The four nodes started without any parameter (the recorder with an output file)."""
    out = tmp_path_factory.mktemp("defaults") / "defaults.mcap"
    module_launcher.start("recorder", params={"output": str(out)})
    for node in ("usbl_driver", "controller", "simulator"):
        module_launcher.start(node)
    yield str(out)


@pytest.mark.parametrize("node", NODES)
def test_live_node_declares_every_registry_setting_with_its_default(
    default_nodes: str, probe: RosProbe, node: str
) -> None:
    settings = node_settings(node)
    declared = _declared(probe, node, [s.name for s in settings])
    for s in settings:
        value = declared[s.name]
        if s.name == "output":
            assert value == default_nodes
        elif s.kind == "strs" and s.default == []:
            assert value in (None, []), (node, s.name, value)  # an empty array is declared without a value
        else:
            assert value == s.default, (node, s.name, value, s.default)


@pytest.mark.parametrize("node", NODES)
def test_use_sim_time_is_refused_at_runtime_on_every_node(
    default_nodes: str, probe: RosProbe, node: str
) -> None:
    (before,) = probe.get_parameters(node, ["use_sim_time"])
    (result,) = probe.set_parameters(node, {"use_sim_time": not before})
    assert (
        not result.successful and "use_sim_time" in result.reason and "read-only after start" in result.reason
    )
    assert probe.get_parameters(node, ["use_sim_time"]) == [before]


def test_huge_gains_are_refused_at_runtime(default_nodes: str, probe: RosProbe) -> None:
    for name, value in (("K3", [1e308, 1e308]), ("K1", [0.0, 1e308, 1e308]), ("k2", 1e308)):
        (result,) = probe.set_parameters("controller", {name: value})
        assert not result.successful and name in result.reason, (name, result.reason)
        assert "above the maximum" in result.reason or "out of range" in result.reason, result.reason
    assert probe.get_parameters("controller", ["K3"]) == [[40.0, 40.0]]


def _only_line(proc: NodeProcess) -> str:
    lines = [line for line in proc.lines if line.strip()]
    assert len(lines) == 1, proc.output
    return lines[0]


def test_one_problem_text_from_the_cli_a_node_start_and_a_runtime_change(
    launcher: ProcessLauncher, probe: RosProbe
) -> None:
    """k2 = -1: the same problem text (the registry's) from --set, -p at start and set_parameters."""
    expected = problem(setting("controller.k2"), -1.0)
    assert expected is not None
    cli = subprocess.run(
        [
            sys.executable,
            "-m",
            "auv_homing_ros.cli",
            "simulate",
            "paper_section6",
            "--set",
            "controller.k2=-1",
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert cli.returncode == 2 and cli.stderr.strip() == f"auv-homing: error: controller.k2: {expected}"

    bad = launcher.start("controller", params={"k2": -1.0}, name="controller_bad")
    assert bad.wait_exit(timeout=60.0) == 2
    line = _only_line(bad)
    assert "FATAL" in line and line.endswith(f"invalid parameter 'k2': {expected}"), line

    for huge in ({"K3": [1e308, 1e308]}, {"desired_speed": 1e308}):
        refused = launcher.start("controller", params=huge, name="controller_huge")
        assert refused.wait_exit(timeout=60.0) == 2
        assert re.search(r"FATAL.*invalid parameter '(K3|desired_speed)'", _only_line(refused))

    launcher.start("controller", name="controller_ok").wait_for_line("fingerprint", timeout=60.0)
    (result,) = probe.set_parameters("controller", {"k2": -1.0})
    assert not result.successful and result.reason == f"parameter 'k2': {expected}"


def test_parameter_file_applies_to_the_node_in_any_namespace(
    launcher: ProcessLauncher, probe: RosProbe, tmp_path: Path
) -> None:
    """config/controller.yaml and a second file overriding k2, both keyed /**/controller, apply to a
    controller started in namespace /auv1; the later file wins."""
    overlay = tmp_path / "k2.yaml"
    overlay.write_text("/**/controller:\n  ros__parameters:\n    k2: 0.05\n")
    proc = launcher.start(
        "controller", params_file=[CONFIG / "controller.yaml", overlay], remaps={"__ns": "/auv1"}
    )
    proc.wait_for_line("fingerprint", timeout=60.0)
    assert _get(probe, "/auv1/controller", ["k2", "K3", "tdoa_timeout"]) == [0.05, [40.0, 40.0], 3.0]
    robust = launcher.start(
        "controller",
        params_file=[CONFIG / "controller.yaml", CONFIG / "controller_robust.yaml"],
        remaps={"__ns": "/auv2"},
        name="controller_robust",
    )
    robust.wait_for_line("fingerprint", timeout=60.0)
    assert _get(probe, "/auv2/controller", ["K1", "tdoa_timeout"]) == [[0.0, 0.04, 0.04], 5.0]
