"""Gain tuning (``campaign/tuning.py``, ``auv-homing tune``): bounds, objective, overlay, report."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from auv_homing_ros.campaign.tuning import (
    INFEASIBLE,
    SAMPLED_FRACTION,
    Gains,
    Problem,
    evaluate,
    search_bounds,
)
from auv_homing_ros.core.sampling import LIMIT
from auv_homing_ros.settings.param_files import node_values, overlay_file, read_parameter_file
from auv_homing_ros.settings.scenario import load_scenario

#: A pinger 110 m away: runs of about 60 s, so a campaign takes well under a second.
NEAR = ("scenario.target_position=[100.0,40.0,30.0]", "scenario.duration=300.0")


def tune_cli(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "auv_homing_ros.cli", "tune", *args],
        capture_output=True,
        text=True,
        timeout=900,
    )


def test_gains_round_trip_through_log_space_and_overrides() -> None:
    scn = load_scenario("paper_section6")
    start = Gains.of(scn.gains)
    assert start == Gains((0.0, 1e-4, 1e-4), 0.025, (40.0, 40.0))
    back = Gains.from_log(start.log(), start.K1[0])
    np.testing.assert_allclose(back.log(), start.log(), rtol=0, atol=1e-12)
    small = Gains((0.0, 1e-5, 2e-6), 0.5, (3.0, 4.0))
    again = load_scenario("paper_section6", list(small.overrides()))
    assert Gains.of(again.gains) == small  # 1e-05 must reach the scenario as a number


def test_search_bounds_stay_below_half_the_sampled_data_bound() -> None:
    scn = load_scenario("paper_section6", ["sensors.ahrs_rate=50.0"])
    bounds = search_bounds(scn, Gains.of(scn.gains), decades=3.0)
    k3_top = math.log10(SAMPLED_FRACTION * LIMIT / 0.02)  # the AHRS period is 20 ms
    assert bounds[3][1] == pytest.approx(k3_top) and bounds[4][1] == pytest.approx(k3_top)
    assert bounds[0] == pytest.approx((-7.0, -1.0))  # K1: 3 decades around 1e-4
    above = Gains((0.0, 1e-4, 1e-4), 0.025, (150.0, 150.0))  # 1.5 x the ceiling of 100 1/s at 100 Hz
    assert search_bounds(load_scenario("paper_section6"), above, 1.0)[3] == pytest.approx(
        (math.log10(15.0), 2.0)
    )
    with pytest.raises(ValueError, match="K3: the start gain 150 is at or above the search's ceiling 100"):
        search_bounds(load_scenario("paper_section6"), above, 0.1)


@pytest.mark.slow
def test_objective_is_the_campaign_figures_and_penalises_a_missed_constraint() -> None:
    problem = Problem("paper_section6", 3, NEAR, ("scenario.start_rpy_deg[2]=angle(-30,30)",), seed=4)
    start = Gains.of(load_scenario("paper_section6", list(NEAR)).gains)
    ev, result = evaluate(problem, start)
    stats = result.statistics()
    assert ev.feasible and ev.success_rate == 1.0
    assert ev.objective == pytest.approx(
        stats["path_over_straight"]["p95"] + stats["miss_distance_m"]["p95"] / stats["success_radius_m"]
    )
    # K1 at 0.04 turns harder than the vehicle's 3 kN·m allow near the pinger (the law does not clip)
    strong = Gains((0.0, 0.04, 0.04), start.k2, start.K3)
    ev2, _ = evaluate(problem, strong)
    assert not ev2.feasible and ev2.objective > INFEASIBLE and "beyond the vehicle's limits" in ev2.reason
    short = Problem("paper_section6", 2, ("scenario.duration=5.0",), seed=4)
    ev3, _ = evaluate(short, start)
    assert ev3.objective == pytest.approx(INFEASIBLE + 1.0) and "2 of 2 runs did not succeed" in ev3.reason


@pytest.mark.slow
def test_tune_writes_an_overlay_that_reproduces_its_report(tmp_path: Path) -> None:
    out = tmp_path / "tune"
    args = [
        "paper_section6",
        *(f"--set={s}" for s in NEAR),
        "--vary",
        "scenario.start_rpy_deg[2]=angle(-60,60)",
    ]
    p = tune_cli(*args, "--runs", "3", "--generations", "2", "--popsize", "1", "--workers", "2",
                 "--compare", "config/controller_robust.yaml", "--out", str(out))  # fmt: skip
    assert p.returncode == 0, p.stderr
    assert "generation 2/2" in p.stderr and "tuned" in p.stdout
    report = json.loads((out / "tune.json").read_text())
    assert {"scenario's gains", "controller_robust.yaml", "tuned"} == set(report["candidates"])
    history = report["search"]["history"]
    assert len(history) == 2 and history[1] <= history[0]
    tuned = report["candidates"]["tuned"]
    start = report["candidates"]["scenario's gains"]
    # the scenario's gains are one of the first candidates: the search can only improve on them
    assert tuned["tuning_campaign"]["objective"] <= start["tuning_campaign"]["objective"]
    # the overlay holds the tuned gains and nothing else, valid for the controller node
    raw = read_parameter_file(out / "controller_tuned.yaml", "controller")
    assert set(raw) == {"K1", "k2", "K3", "saturate"}
    values = node_values("controller", raw, "overlay")
    assert values == {**{k: tuned["gains"][k] for k in ("K1", "k2", "K3")}, "saturate": False}
    # loading the overlay and running the fresh campaign again gives the reported figure
    problem = Problem("paper_section6", 3, NEAR, ("scenario.start_rpy_deg[2]=angle(-60,60)",), seed=0)
    fresh, _ = evaluate(problem, Gains.of(values), seed=report["validation"]["seed"])  # saturate off
    assert fresh.objective == pytest.approx(tuned["fresh_campaign"]["objective"], rel=1e-12)
    assert {Path(f).name for f in report["figures"]} == {"tuning.png", "histograms.png", "trajectories.png"}


def test_bad_arguments_are_one_line_and_write_nothing(tmp_path: Path) -> None:
    out = tmp_path / "tune"
    p = tune_cli("paper_section6", "--runs", "0", "--out", str(out))
    assert p.returncode == 2 and "--runs: expected a positive number, got 0" in p.stderr
    assert "\n" not in p.stderr.strip()
    not_overlay = tmp_path / "x.yaml"
    not_overlay.write_text("just: text\n")
    p = tune_cli("paper_section6", "--compare", str(not_overlay), "--out", str(out))
    assert p.returncode == 2 and str(not_overlay) in p.stderr and "\n" not in p.stderr.strip()
    assert not out.exists()


def test_overlay_file_writes_only_the_given_values() -> None:
    text = overlay_file("controller", {"k2": 0.05}, "first line\nsecond")
    assert text.startswith("# first line\n# second\n/**/controller:\n  ros__parameters:\n")
    assert text.rstrip().endswith("k2: 0.05") and "K1" not in text
