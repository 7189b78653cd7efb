"""The benchmark scripts' own logic: what the robustness campaign runs, the between-pings verdicts,
and how the suite turns a script's figures into rows of the targets table."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType
from typing import Any

import pytest
import yaml

from auv_homing_ros.settings.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))  # the suite lives outside the installed package
from suite.external import carry_forward, parse_bench_output  # noqa: E402
from suite.report import _external, _selection, _table  # noqa: E402
from suite.suite import external_targets  # noqa: E402


def _script(name: str) -> ModuleType:
    """Import ``benchmarks/<name>.py`` (not a package) as a module."""
    spec = importlib.util.spec_from_file_location(name, ROOT / "benchmarks" / f"{name}.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module  # dataclasses and pickling look the module up by name
    spec.loader.exec_module(module)
    return module


def test_robustness_campaign_runs_the_shipped_controller_overlay() -> None:
    """Every campaign run uses config/controller_robust.yaml's values, through the scenario (law
    gains) and the supervisor (timeouts); the file is what a vehicle loads after controller.yaml."""
    bench = _script("bench_robustness")
    overlay = yaml.safe_load((ROOT / "config" / "controller_robust.yaml").read_text())
    values = overlay["/**/controller"]["ros__parameters"]
    onboard = bench.onboard_settings()
    scn = load_scenario("paper_section6", values=onboard)
    params = bench.supervisor_params(scn)
    assert list(scn.get("controller.K1")) == values["K1"]
    assert params.tdoa_timeout == values["tdoa_timeout"]
    assert load_scenario("paper_section6").get("controller.K1") != scn.get("controller.K1")


def test_robustness_overlay_with_an_unknown_key_is_refused(tmp_path: Path) -> None:
    bench = _script("bench_robustness")
    bad = tmp_path / "overlay.yaml"
    bad.write_text("controller:\n  ros__parameters:\n    K1: [0.0, 0.1, 0.1]\n    tdoa_timout: 5.0\n")
    with pytest.raises(SystemExit, match="'tdoa_timout' is neither"):
        bench.onboard_settings(bad)
    bad.write_text("usbl_driver:\n  ros__parameters: {}\n")
    with pytest.raises(SystemExit, match="not a controller parameter file"):
        bench.onboard_settings(bad)


def _row(mode: str, period: float, path: float, dev: float, yaw: float = 0.0) -> dict[str, Any]:
    return {
        "mode": mode,
        "ping_period_s": period,
        "path_length_m": path,
        "max_deviation_m": dev,
        "yaw_overshoot_deg": yaw,
        "pitch_overshoot_deg": 2.0,
    }


def test_between_pings_verdicts_compare_each_mode_with_the_continuous_run() -> None:
    bench = _script("bench_between_pings")
    rows = [
        _row("continuous", 0.01, 100.0, 0.0, yaw=1.0),
        _row("hold", 1.0, 99.0, 0.5, yaw=1.5),
        _row("rotate", 1.0, 100.1, 0.1, yaw=1.0),
        _row("hold", 2.0, 100.2, 0.2, yaw=1.0),  # here the hold is the closer one
        _row("rotate", 2.0, 101.0, 0.9, yaw=1.4),
    ]
    got = {(f["name"].split(",")[0], f["name"].split(", ")[1].split(" ")[0]): f for f in bench.verdicts(rows)}
    assert {k: f["met"] for k, f in got.items()} == {
        ("path length", "1"): True,
        ("largest distance from the continuous run", "1"): True,
        ("yaw turn overshoot", "1"): True,
        ("pitch turn overshoot", "1"): True,  # equal overshoots are not worse
        ("path length", "2"): False,
        ("largest distance from the continuous run", "2"): False,
        ("yaw turn overshoot", "2"): False,
        ("pitch turn overshoot", "2"): True,
    }
    assert got[("path length", "1")]["median"] == pytest.approx(0.1)
    assert got[("path length", "1")]["baseline"] == {"hold": pytest.approx(1.0)}


def test_script_figures_with_a_target_become_rows_of_the_targets_table() -> None:
    out = "table\nBENCH_JSON " + (
        '{"figures": [{"name": "success rate", "unit": "%", "median": 98.5, "target": ">= 99 %",'
        ' "met": false}, {"name": "closest approach", "unit": "m", "median": 0.05}]}'
    )
    figures = parse_bench_output(out)
    assert figures is not None and len(figures) == 2
    rows = external_targets(
        {
            "benchmarks/a.py": {"status": "measured", "figures": figures},
            "benchmarks/b.py": {"status": "failed (exit 1)"},
        }
    )
    assert rows == [
        {
            "figure": "success rate (benchmarks/a.py)",
            "target": ">= 99 %",
            "measured": "98.5 %",
            "verdict": "not met",
        },
        {
            "figure": "figures of benchmarks/b.py",
            "target": "reported (no numeric target)",
            "measured": "failed (exit 1)",
            "verdict": "n/a",
        },
    ]


def test_report_tables_keep_a_pipe_inside_its_cell() -> None:

    header, rule, row, end = _table(["figure", "value"], [["|a - b|", "0.5"]])
    assert (header, rule, end) == ("| figure | value |", "|---|---|", "")
    assert row == "| \\|a - b\\| | 0.5 |"


def test_every_benchmark_script_is_in_the_suite() -> None:
    from suite.external import EXTERNAL_SCRIPTS

    scripts = {f"benchmarks/{p.name}" for p in (ROOT / "benchmarks").glob("bench_*.py")}
    assert scripts == set(EXTERNAL_SCRIPTS)


def test_a_signal_cycle_is_clean_only_when_gone_in_time_with_a_stop_status() -> None:
    bench = _script("bench_signals")
    sigint, sigterm = 2, 15
    assert bench.clean(0, 0.4, False, [], sigint)
    assert bench.clean(-sigint, 0.1, False, [], sigint)  # landed before start-up: the default action
    assert bench.clean(128 + sigterm, 0.1, False, [], sigterm)
    assert not bench.clean(1, 0.4, False, [], sigint)  # an error exit
    assert not bench.clean(-11, 0.4, False, [], sigint)  # SIGSEGV
    assert not bench.clean(-sigterm, 0.4, False, [], sigint)  # another signal's status
    assert not bench.clean(0, None, False, [], sigint)  # still running at the limit (killed)
    assert not bench.clean(0, bench.EXIT_LIMIT_S + 0.1, False, [], sigint)
    assert not bench.clean(0, 0.4, True, [], sigint)  # exited by itself before the signal
    assert not bench.clean(0, 0.4, False, ["Traceback (most recent call last)"], sigint)


def test_a_traceback_is_the_packages_only_when_a_statement_of_the_package_raised_it() -> None:
    """Outputs of bench_signals cycles (shortened): start-up tracebacks, a hung node's abort, a
    KeyboardInterrupt while the entry module was being loaded, and one raised in the package."""
    bench = _script("bench_signals")
    swallowed_then_hung = (
        "Exception ignored in: <function _get_module_lock.<locals>.cb at 0x7f5b>\n"
        "Traceback (most recent call last):\n"
        '  File "<frozen importlib._bootstrap>", line 207, in cb\n'
        "KeyboardInterrupt: \n"
        "[INFO] [controller]: state: waiting\n"
        "Fatal Python error: Aborted\n\n"
        "Current thread 0x00007f5b (most recent call first):\n"
        '  File "/work/main/auv_homing_ros/ros/process.py", line 128 in spin_until_stopped\n'
    )
    loading_entry = (
        "Traceback (most recent call last):\n"
        '  File "/venv/bin/controller", line 3, in <module>\n'
        "    from auv_homing_ros.ros.entry import controller\n"
        '  File "/work/main/auv_homing_ros/ros/entry.py", line 0, in <module>\n'
        "KeyboardInterrupt\n"
    )
    raised_in_package = (
        "Traceback (most recent call last):\n"
        '  File "/work/main/auv_homing_ros/ros/process.py", line 240, in run_node\n'
        "KeyboardInterrupt\n"
    )
    assert bench.where(swallowed_then_hung) == "start-up"
    assert bench.where(loading_entry) == "start-up"
    assert bench.where(raised_in_package) == "package"
    assert bench.where("[INFO] [controller]: stopped by SIGINT\n") == ""


def test_carry_forward_fills_only_not_selected_scripts_and_marks_their_origin() -> None:
    not_selected = "not measured (not selected: this run's `--scripts` left it out)"
    fig = {"name": "cycles clean", "median": 200, "target": "all", "met": True}
    previous = {
        "date_utc": "2026-12-01 10:00 UTC",
        "machine": {"git_commit": "abc1234"},
        "external": {
            "benchmarks/a.py": {"measures": "a", "status": "measured", "figures": [fig]},
            "benchmarks/b.py": {"measures": "b", "status": "measured", "figures": [fig]},
            "benchmarks/c.py": {"measures": "c", "status": "failed (exit 1)"},
        },
    }
    external = {
        "benchmarks/a.py": {"measures": "a", "status": not_selected},
        "benchmarks/b.py": {"measures": "b", "status": "measured", "figures": [dict(fig, median=199)]},
        "benchmarks/c.py": {"measures": "c", "status": not_selected},
        "benchmarks/d.py": {"measures": "d", "status": not_selected},
    }
    assert carry_forward(external, previous) == ["benchmarks/a.py"]
    assert external["benchmarks/a.py"]["carried_from"] == {
        "commit": "abc1234",
        "date_utc": "2026-12-01 10:00 UTC",
    }
    assert external["benchmarks/b.py"]["figures"][0]["median"] == 199  # measured here: kept
    assert external["benchmarks/c.py"]["status"] == not_selected  # the earlier run failed it
    assert external["benchmarks/d.py"]["status"] == not_selected  # the earlier run did not have it
    rows = {r["figure"]: r for r in external_targets(external)}
    assert "cycles clean (benchmarks/a.py, measured at abc1234 on 2026-12-01 10:00 UTC)" in rows
    assert "cycles clean (benchmarks/b.py)" in rows
    # Carried again by a later run: the origin stays the run that measured it.
    later = {"date_utc": "2026-12-02", "machine": {"git_commit": "def5678"}, "external": external}
    again = {"benchmarks/a.py": {"measures": "a", "status": not_selected}}
    carry_forward(again, later)
    assert again["benchmarks/a.py"]["carried_from"]["commit"] == "abc1234"
    # The report names the origin in the header and at the script's section.
    res = {
        "scripts_selected": ["benchmarks/b.py"],
        "scripts_carried": ["benchmarks/a.py"],
        "external": external,
    }
    text = "\n".join(_selection(res) + _external(res))
    assert "**Carried from earlier runs**" in text and "`a.py` (measured at abc1234" in text
    assert "measured, at abc1234 on 2026-12-01 10:00 UTC (carried from that run)" in text
