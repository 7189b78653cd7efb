"""ROS 2 parameter files generated from and read through the settings registry.

:func:`parameter_file` writes a node's file: every parameter the node declares, with its default
(or the given values) and one comment above it (description, unit, range, whether it is read-only).
The shipped ``config/<node>.yaml`` files are this text (``auv-homing params --write config``; a test
compares them). Their key ``/**/<node>`` applies a file to the node in any namespace.
:func:`read_parameter_file` and :func:`node_values` read a file (e.g. the hand-written overlay
``config/controller_robust.yaml``) and validate its values with the registry.
"""

from __future__ import annotations

import textwrap
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import yaml

from auv_homing_ros.errors import ConfigError
from auv_homing_ros.settings.registry import node_setting, node_settings
from auv_homing_ros.settings.setting import Setting
from auv_homing_ros.settings.values import validated

__all__ = [
    "SHIPPED_NODES",
    "node_values",
    "overlay_file",
    "parameter_file",
    "read_parameter_file",
    "write_parameter_files",
    "yaml_value",
]

#: The nodes whose parameter files ship in ``config/``.
SHIPPED_NODES = ("controller", "usbl_driver", "simulator")

_HEADER = """\
# Parameters of the {node} node with their defaults, generated from the settings registry
# (auv_homing_ros/settings/): do not edit here, edit the registry and run
# `auv-homing params --write config`. Load with
#   ros2 run auv_homing_ros {node} --ros-args --params-file config/{node}.yaml
# The key /**/{node} applies the file to the node in any namespace. Doubles need a decimal point.
"""


def yaml_value(value: Any) -> str:
    """``value`` as one line of YAML flow style (floats keep their decimal point, as rcl needs)."""
    text = yaml.safe_dump(value, default_flow_style=True, width=1 << 20)
    return text.split("\n", 1)[0]


def _comment(s: Setting, node: str) -> list[str]:
    fixed = "settable at runtime" if s.is_runtime(node) else "read-only"
    return textwrap.wrap(
        f"{s.summary()} ({fixed})",
        width=100,
        initial_indent="    # ",
        subsequent_indent="    #   ",
        break_on_hyphens=False,
    )


def node_values(node: str, values: Mapping[str, Any], where: str) -> dict[str, Any]:
    """``values`` (by parameter name) validated as parameters of ``node``.

    Raises :class:`~auv_homing_ros.errors.ConfigError` ``"<where>: ..."`` for a name the node does not
    declare or a value the registry refuses (the registry's problem text).
    """
    out = {}
    for name, value in values.items():
        s = node_setting(node, name)
        if s is None:
            known = ", ".join(sorted(x.name for x in node_settings(node)))
            raise ConfigError(f"{where}: node '{node}' has no parameter {name!r} (it has: {known})")
        out[name] = validated(s, value, f"{where}: parameter '{name}'")
    return out


def parameter_file(node: str, values: Mapping[str, Any] | None = None, key: str | None = None) -> str:
    """The parameter file of ``node``: every parameter with its comment; ``values`` replace defaults.

    ``key`` is the file's node key (default ``/**/<node>``). The header is written for the default
    file only (without ``values``). ``values`` are validated (ConfigError).
    """
    given = node_values(node, values or {}, f"parameters of {node}")
    lines = [] if values else _HEADER.format(node=node).splitlines()
    lines += [f"{key or '/**/' + node}:", "  ros__parameters:"]
    for s in node_settings(node):
        lines += _comment(s, node)
        lines.append(f"    {s.name}: {yaml_value(given.get(s.name, s.default))}")
    return "\n".join(lines) + "\n"


def overlay_file(node: str, values: Mapping[str, Any], header: str = "") -> str:
    """A parameter file of ``node`` with only ``values`` (validated, ConfigError), each commented.

    ``header`` (lines without ``#``) goes on top as comments; load the file after the node's full
    file (later files win).
    """
    given = node_values(node, values, f"parameters of {node}")
    lines = [f"# {line}".rstrip() for line in header.splitlines()]
    lines += [f"/**/{node}:", "  ros__parameters:"]
    for s in node_settings(node):
        if s.name in given:
            lines += _comment(s, node)
            lines.append(f"    {s.name}: {yaml_value(given[s.name])}")
    return "\n".join(lines) + "\n"


def write_parameter_files(folder: str | Path, nodes: tuple[str, ...] = SHIPPED_NODES) -> list[Path]:
    """Write ``<folder>/<node>.yaml`` for each of ``nodes``; the paths written."""
    out = []
    for node in nodes:
        path = Path(folder) / f"{node}.yaml"
        path.write_text(parameter_file(node))
        out.append(path)
    return out


def read_parameter_file(path: str | Path, node: str) -> dict[str, Any]:
    """The ``ros__parameters`` of ``node`` in a ROS 2 parameter file, not yet validated.

    The node's key may be ``/**/node``, ``node`` or ``/node``; see :func:`node_values` to validate.

    Raises :class:`~auv_homing_ros.errors.ConfigError` when the file cannot be read or has no
    parameters for ``node``.
    """
    p = Path(path)
    try:
        doc = yaml.safe_load(p.read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise ConfigError(f"{p}: cannot read a parameter file ({exc})") from None
    if isinstance(doc, dict):
        for key in (f"/**/{node}", node, f"/{node}"):
            section = doc.get(key)
            if isinstance(section, dict) and isinstance(section.get("ros__parameters"), dict):
                return dict(section["ros__parameters"])
    raise ConfigError(f"{p}: not a {node} parameter file (no /**/{node}: ros__parameters: mapping)")
