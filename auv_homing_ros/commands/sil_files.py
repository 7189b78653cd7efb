"""The per-node parameter files of one SIL run, from the settings registry and the scenario.

:class:`SilOptions` is what one run does (the ``sil`` sub-command's options as a typed object);
:func:`write_run_files` writes, into the run's folder, the array file the driver and the controller
share (so their geometry fingerprints agree) and one parameter file per node: the controller and
the driver get the scenario's settings they declare (:func:`scenario_params`: law, supervision,
ping check; the driver's ``device``), the simulator the scenario file and the ``--set`` items
(``scenario_set``); ``--param NODE.NAME=VALUE`` items are validated by the registry
(:func:`parse_node_params`) and override them.
"""

from __future__ import annotations

import argparse
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from auv_homing_ros.errors import ConfigError
from auv_homing_ros.interfaces.topics import DEFAULT_RECORD_TOPICS, USBL_TDOA
from auv_homing_ros.settings.param_files import node_values, parameter_file
from auv_homing_ros.settings.registry import node_setting, node_settings
from auv_homing_ros.settings.scenario import Scenario

__all__ = ["SilOptions", "controller_params", "parse_node_params", "scenario_params", "write_run_files"]

_STALL_TIMEOUT = node_setting("controller", "stall_timeout").default  # type: ignore[union-attr]


@dataclass(frozen=True)
class SilOptions:
    """What one SIL run does (the ``sil`` sub-command's options, as a typed object)."""

    scenario: str
    """Scenario file or name in config/scenarios."""
    overrides: tuple[str, ...] = ()
    """``--set KEY=VALUE`` scenario overrides."""
    params: tuple[str, ...] = ()
    """``--param NODE.NAME=VALUE`` node parameters."""
    record: str | None = None
    """MCAP file to record every topic to."""
    record_arrivals: bool = False
    """Record ``usbl/arrivals`` but not ``usbl/tdoa`` (``auv-homing rerun`` rebuilds the TDOAs)."""
    start_delay: float = 0.0
    """Wall seconds from every endpoint matched to t = 0 (the simulator waits at least 0.5 s)."""
    range: bool = False
    """The simulator also publishes usbl/range."""
    rate: float = 0.0
    """Real-time factor the simulator paces to (0: as fast as the lock-stepped loop runs)."""
    frames: str = "ned_frd"
    """frame_convention of every node."""
    domain_id: int | None = None
    """ROS_DOMAIN_ID of the nodes (None: a free one)."""
    timeout: float | None = None
    """Wall-time limit of the run [s] (None: 120 + 10 x duration)."""
    no_lockstep: bool = False
    """Let the simulator run free at ``rate``."""
    pipeline: bool = False
    """Lockstep with one step of command delay."""
    log_dir: str | None = None
    """Keep the generated files and node logs here."""
    executor: str = "single"
    """rclpy executor of every node (``single`` or ``events``)."""
    progress: float = 5.0
    """Seconds between progress lines on stderr (0: none)."""
    check: bool = False
    """Exit 1 when the vehicle does not arrive."""

    @classmethod
    def from_args(cls, args: argparse.Namespace) -> SilOptions:
        """The options of parsed ``sil`` arguments."""
        return cls(
            scenario=args.scenario,
            overrides=tuple(args.overrides),
            params=tuple(args.params),
            record=args.record,
            record_arrivals=args.record_arrivals,
            start_delay=args.start_delay,
            range=args.range,
            rate=args.rate,
            frames=args.frames,
            domain_id=args.domain_id,
            timeout=args.timeout,
            no_lockstep=args.no_lockstep,
            pipeline=args.pipeline,
            log_dir=args.log_dir,
            executor=args.executor,
            progress=args.progress,
            check=args.check,
        )


def _write_params(
    path: Path, node: str, params: Mapping[str, Any], extra: Mapping[str, Mapping[str, Any]]
) -> Path:
    """The parameter file of ``node`` for this run (registry-validated ``params``, then ``--param``)."""
    path.write_text(parameter_file(node, {**params, **extra.get(node, {})}, key=node))
    return path


def parse_node_params(items: list[str], nodes: set[str]) -> dict[str, dict[str, Any]]:
    """``--param NODE.NAME=VALUE`` items → ``{node: {name: value}}``, each validated by the registry.

    YAML values; raises ConfigError (one line) before any process starts.
    """
    out: dict[str, dict[str, Any]] = {}
    for item in items:
        key, sep, text = item.partition("=")
        node, dot, name = key.strip().partition(".")
        if not sep or not dot or not name:
            raise ConfigError(
                f"--param {item!r}: expected NODE.NAME=VALUE, e.g. controller.current_hold_timeout=5.0"
            )
        if node not in nodes:
            raise ConfigError(
                f"--param {item!r}: no node {node!r} in this run (nodes: {', '.join(sorted(nodes))})"
            )
        try:
            value = yaml.safe_load(text)
        except yaml.YAMLError:
            raise ConfigError(f"--param {item!r}: value {text!r} is not valid YAML") from None
        out.setdefault(node, {}).update(node_values(node, {name: value}, f"--param {node}"))
    return out


def controller_params(scn: Scenario) -> dict[str, Any]:
    """The controller parameters a scenario sets: its law, supervision and ping-check settings."""
    return scenario_params(scn, "controller")


def scenario_params(scn: Scenario, node: str) -> dict[str, Any]:
    """The parameters of ``node`` that are scenario settings, with the scenario's values."""
    return {s.name: scn.get(s.key) for s in node_settings(node) if s.scenario and s.has_default}


def write_run_files(scn: Scenario, workdir: Path, args: SilOptions) -> dict[str, Path]:
    """The array and per-node parameter files of one run; returns the parameter files.

    The controller gets the scenario's settings (:func:`controller_params`); the simulator the
    scenario file and the ``--set`` overrides (parameter ``scenario_set``).
    """
    nodes = {"simulator", "usbl_driver", "controller", *(("recorder",) if args.record else ())}
    extra = parse_node_params(list(args.params), nodes)
    array_file = workdir / "array.yaml"
    array_file.write_text(
        yaml.safe_dump(
            {"receivers": scn.array.receivers.tolist(), "offset": scn.array.offset.tolist()},
            default_flow_style=None,
        )
    )
    vehicle = scn.raw["vehicle"]
    if not isinstance(vehicle, str):
        vehicle_file = workdir / "vehicle.yaml"
        vehicle_file.write_text(yaml.safe_dump(vehicle))
        vehicle = str(vehicle_file)
    elif Path(vehicle).suffix:
        vehicle = str(Path(vehicle).resolve())
    common = {"use_sim_time": True, "frame_convention": args.frames, "executor": args.executor}
    geometry = {"array": str(array_file), "sound_speed": float(scn.array.sound_speed)}
    record_topics = extra.get("recorder", {}).get("topics") or (
        [t for t in DEFAULT_RECORD_TOPICS if t != USBL_TDOA.name] if args.record_arrivals else []
    )
    files = {
        "usbl_driver": _write_params(
            workdir / "usbl_driver.yaml",
            "usbl_driver",
            # One ping policy: the driver checks each ping with the scenario's settings (its device and
            # ping check), as the controller does; in lockstep the simulator waits for its answers.
            {
                **scenario_params(scn, "usbl_driver"),
                **common,
                **geometry,
                "answer_inputs": not args.no_lockstep,
            },
            extra,
        ),
        "controller": _write_params(
            workdir / "controller.yaml",
            "controller",
            {**controller_params(scn), **common, **geometry, "vehicle": vehicle},
            extra,
        ),
        "simulator": _write_params(
            workdir / "simulator.yaml",
            "simulator",
            {
                "frame_convention": args.frames,
                "scenario": str(Path(scn.source).resolve()),
                "scenario_set": list(args.overrides),
                "rate": float(args.rate),
                "lockstep": not args.no_lockstep,
                "pipeline": args.pipeline,
                "publish_range": args.range,
                "summary_file": str(workdir / "summary.json"),
                "progress_file": str(workdir / "progress.json"),
                # a stall as long as the controller's stall timeout (which would send it to safe)
                "stall_gap": float(extra.get("controller", {}).get("stall_timeout", _STALL_TIMEOUT)),
                "executor": args.executor,
                "exit_on_end": True,
                # With --record: t = 0 holds until the recorder subscribes to every topic.
                "start_wait_node": "recorder" if args.record else "",
                "start_wait_topics": record_topics,
                "start_delay": max(args.start_delay, 0.5),
            },
            extra,
        ),
    }
    if args.record:
        files["recorder"] = _write_params(
            workdir / "recorder.yaml",
            "recorder",
            {
                "use_sim_time": True,
                "output": str(Path(args.record).resolve()),
                "executor": args.executor,
                **({"topics": record_topics} if record_topics else {}),
            },
            extra,
        )
    return files
