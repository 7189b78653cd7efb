"""Gain tuning: ``auv-homing tune`` on the paper scenario from any heading, in currents up to 1 m/s.

Runs the command as a user would (its own worker processes, one per usable core): headings uniform
on the circle (``angle()``), currents uniform in the 1 m/s ball, a 1800 s time limit and the law's
commands clipped to the vehicle's limits (``controller.saturate=true``: unclipped, the paper's law
exceeds them from such starts, which the objective counts as infeasible). Differential evolution
over ``--runs``-run campaigns, then every candidate on a fresh campaign of ``--validate-runs`` runs
with another seed: the scenario's (paper's) gains, ``config/controller_robust.yaml`` and the tuned
gains.

Figures: the fresh campaign's objective of the tuned gains beside the two others (target: below
both, every run succeeding), its success rate, and the wall time of the search and of the whole
command. Prints the command's table and ``BENCH_JSON {...}``.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from suite.external import print_figures

REPO = Path(__file__).resolve().parents[1]
VARY = ("scenario.start_rpy_deg[2]=angle()", "scenario.current=ball(1.0)")
SETS = ("scenario.duration=1800", "controller.saturate=true")
ROBUST = REPO / "config" / "controller_robust.yaml"
TUNED, PAPER, ROBUST_NAME = "tuned", "scenario's gains", ROBUST.name


def command(args: argparse.Namespace, out: Path) -> list[str]:
    """The ``auv-homing tune`` command line of this benchmark."""
    argv = [str(Path(sys.prefix) / "bin" / "auv-homing"), "tune", "paper_section6", "--runs", str(args.runs)]
    for s in SETS:
        argv += ["--set", s]
    for v in VARY:
        argv += ["--vary", v]
    argv += ["--popsize", str(args.popsize), "--generations", str(args.generations)]
    argv += ["--validate-runs", str(args.validate_runs), "--compare", str(ROBUST), "--out", str(out)]
    return argv


def _summary(name: str, fresh: dict[str, Any]) -> str:
    """One gain set's fresh campaign in words."""
    why = f" ({fresh['reason']})" if fresh["reason"] else ""
    return (
        f"{name}: {fresh['success_rate']:.1%} succeed, p95 path {fresh['path_over_straight_p95']:.3f}, "
        f"p95 miss {fresh['miss_distance_p95_m']:.4f} m{why}"
    )


def figures(report: dict[str, Any], wall_s: float) -> list[dict[str, Any]]:
    """The benchmark's figures from the command's ``tune.json``."""
    fresh = {name: c["fresh_campaign"] for name, c in report["candidates"].items()}
    tuned, others = fresh[TUNED], {n: fresh[n] for n in (PAPER, ROBUST_NAME)}
    runs = report["validation"]["runs"]
    best_other = min(o["objective"] for o in others.values())
    beats = tuned["objective"] < best_other and tuned["success_rate"] == 1.0
    return [
        {
            "name": f"tuned gains on a fresh {runs}-run campaign (other seed), objective: p95 path ratio + "
            "p95 miss / success radius",
            "unit": "",
            "median": tuned["objective"],
            "baseline": {n: o["objective"] for n, o in others.items()},
            "target": "below the paper's gains and controller_robust.yaml, every run succeeding",
            "met": bool(beats),
            "note": "; ".join(_summary(n, o) for n, o in fresh.items()),
        },
        {
            "name": "tuned gains: success rate on the fresh campaign",
            "unit": "%",
            "median": 100.0 * tuned["success_rate"],
            "n": runs,
        },
        {
            "name": f"tuning search: {report['search']['evaluations']} campaigns of {report['runs']} runs "
            f"({report['search']['generations']} generations)",
            "unit": "s",
            "median": report["search"]["wall_s"],
            "note": f"whole command (search, fresh campaigns of 3 gain sets, figures): {wall_s:.0f} s",
        },
    ]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=24, help="runs of each candidate's campaign")
    ap.add_argument("--popsize", type=int, default=3)
    ap.add_argument("--generations", type=int, default=5)
    ap.add_argument("--validate-runs", type=int, default=150)
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="bench_tune_") as tmp:
        out = Path(tmp) / "tune"
        argv_tune = command(args, out)
        print("$ " + " ".join(argv_tune[1:]), flush=True)
        t0 = time.perf_counter()
        # The command's progress (stderr) passes through; its table (stdout) is printed after it.
        env = dict(os.environ, MPLBACKEND="Agg")
        proc = subprocess.run(argv_tune, env=env, text=True, stdout=subprocess.PIPE)
        wall = time.perf_counter() - t0
        print(proc.stdout, end="")
        if proc.returncode != 0:
            raise SystemExit(f"auv-homing tune failed with status {proc.returncode} (its output is above)")
        report = json.loads((out / "tune.json").read_text())
    found = figures(report, wall)
    print_figures(found)
    return 0


if __name__ == "__main__":
    sys.exit(main())
