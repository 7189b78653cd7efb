"""The ``auv-homing`` command a user meets: help text, ``--check``, a missing scenario."""

from __future__ import annotations

import argparse
import re
import subprocess
import sys

import pytest

from auv_homing_ros.cli import build_parser
from auv_homing_ros.settings.scenario import scenarios_dir


def cli(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "auv_homing_ros.cli", *args], capture_output=True, text=True, timeout=900
    )


def _choices() -> dict[str, argparse.ArgumentParser]:
    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    return dict(sub.choices)


COMMANDS = (
    "simulate", "demo", "sil", "params", "info", "recover", "replay", "rerun", "plot", "montecarlo", "tune",
)  # fmt: skip


def test_every_command_is_listed_here() -> None:
    assert set(_choices()) == set(COMMANDS)


@pytest.mark.parametrize("command", COMMANDS)
def test_help_has_a_description_and_no_rest_markup(command: str) -> None:
    text = _choices()[command].format_help()
    usage, _, rest = text.partition("\n\n")
    assert usage.startswith(f"usage: auv-homing {command}")
    description = rest.split("\n\n")[0]
    assert not description.startswith(("positional arguments", "options")), f"{command}: no description"
    assert len(description.split()) >= 8, description
    for markup in ("``", ":func:", ":class:", ":mod:", ":meth:", ":data:"):
        assert markup not in text, (command, markup)


def test_top_level_help_lists_every_command_with_its_help() -> None:
    text = build_parser().format_help()
    for command in COMMANDS:
        assert re.search(rf"^\s+{command}\s+\S", text, re.M), command


@pytest.mark.slow
def test_simulate_check_exits_1_when_the_vehicle_does_not_arrive() -> None:
    short = cli("simulate", "paper_section6", "--set", "scenario.duration=5.0", "--check")
    assert short.returncode == 1, short.stderr
    assert "arrived: no" in short.stdout and "did not arrive" in short.stderr
    assert cli("simulate", "paper_section6", "--set", "scenario.duration=5.0").returncode == 0
    near = cli("simulate", "paper_section6", "--set", "scenario.target_position=[60.0,20.0,30.0]", "--check")
    assert near.returncode == 0, near.stderr
    assert "arrived: yes" in near.stdout


@pytest.mark.slow
def test_montecarlo_check_compares_the_success_rate() -> None:
    args = ("montecarlo", "paper_section6", "--runs", "2", "--set", "scenario.duration=5.0")
    assert cli(*args).returncode == 0
    failed = cli(*args, "--check")
    assert failed.returncode == 1 and "success rate 0.0 % < 100.0 %" in failed.stderr, failed.stderr
    assert cli(*args, "--check", "0.0").returncode == 0


def test_a_missing_scenario_lists_the_shipped_names() -> None:
    p = cli("simulate", "no_such_scenario")
    assert p.returncode == 2
    line = p.stderr.strip()
    assert "\n" not in line and "no_such_scenario" in line
    names = sorted(f.stem for f in scenarios_dir().glob("*.yaml"))
    assert len(names) >= 3 and all(name in line for name in names), line
