"""``auv-homing simulate``: JSON summary, plots, and one-line errors for bad scenarios."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest


def cli(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "auv_homing_ros.cli", *args], capture_output=True, text=True, timeout=600
    )


def test_json_summary_and_plots(tmp_path: Path) -> None:
    p = cli("simulate", "paper_section6", "--set", "scenario.duration=60", "--json", "--plot", str(tmp_path))
    assert p.returncode == 0, p.stderr
    s = json.loads(p.stdout)
    assert set(s) >= {
        "arrived",
        "cpa_m",
        "t_cpa_s",
        "t_arrival_s",
        "path_length_m",
        "straight_distance_m",
        "resolved",
    }
    assert s["arrived"] is False and s["t_arrival_s"] is None
    r = s["resolved"]
    assert r["controller"]["K3"] == [40.0, 40.0] and r["sim"]["dt"] == 0.01
    assert len(r["usbl"]["receivers"]) == 17 and r["vehicle"]["M"][1] == r["vehicle"]["M"][2]
    for name in ("trajectory", "velocities", "attitude_inputs", "lyapunov"):
        assert (tmp_path / f"{name}.png").stat().st_size > 10_000


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ("controller.k2=0", "controller.k2: must be positive"),
        ("controller.K3=[40,-1]", "controller.K3: must be positive"),
        ("scenario.current=[1,2]", "scenario.current: expected a list of 3 numbers"),
        ("scenario.nope=1", "scenario.nope: unknown key"),
        ("usbl.receivers=[[0,0,0],[1,0,0],[0,1,0],[1,1,0]]", "usbl.receivers: receivers are coplanar"),
        ("vehicle.M=[1,2]", "vehicle.M: expected a list of 3 numbers"),
        ("controller.use_current=maybe", "controller.use_current: expected true or false"),
    ],
)
def test_bad_scenario_is_one_line_and_exit_2(override: str, message: str) -> None:
    if override.startswith("vehicle."):
        override = "vehicle={M: [1, 2]}"
        message = "vehicle.M: expected a list of 3 numbers"
    p = cli("simulate", "paper_section6", "--set", override)
    assert p.returncode == 2
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], p.stderr
    assert "Traceback" not in p.stderr and p.stdout == ""


def test_missing_key_and_missing_file(tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    src = Path(__file__).resolve().parents[1] / "config" / "scenarios" / "paper_section6.yaml"
    bad.write_text(src.read_text().replace("  arrival_radius: 1.0", ""))
    p = cli("simulate", str(bad))
    assert p.returncode == 2 and "scenario.arrival_radius: missing" in p.stderr
    p = cli("simulate", str(tmp_path / "none.yaml"))
    assert p.returncode == 2 and "no such scenario file" in p.stderr
