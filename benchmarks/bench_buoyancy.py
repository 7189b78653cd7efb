"""Net buoyancy: how much the paper's law tolerates, and the heave-compensation option beyond it.

Runs the paper's Section VI scenario (config/scenarios/paper_section6.yaml) with the scenario's
vehicle made buoyant (B = W (1 + x), x = 0 … 1 %) or heavy (x < 0), for the paper's law and for
``ControlGains.heave_compensation`` (d_d from [V_d, v_r,y, v_r,z] + v_c: beyond the paper), and
prints per case: whether the USBL array centre arrives within the arrival radius before the time
limit, the miss distance (true closest approach of the array centre: the simulation goes on past the
arrival radius until the range grows, ``scenario.stop_at: overflight``), the first pass's closest
approach, the arrival time, the path length and the heave through the water at the closest
approach (the log row nearest it).

The targets are the issue's acceptance: the 0.2 % buoyant vehicle arrives, and with the option
the 1 % buoyant one does. Usage::

    python benchmarks/bench_buoyancy.py [--scenario NAME] [--percent 0 0.1 ...] [--set KEY=VALUE] [--json]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
import time
from typing import Any

import numpy as np
from suite.external import print_figures

from auv_homing_ros.settings.scenario import Scenario, load_scenario
from auv_homing_ros.simulation.run import inputs_of, simulate_inputs

#: Net buoyancy swept, percent of W (positive: buoyant, negative: heavy).
PERCENT = (0.0, 0.05, 0.1, 0.2, 0.3, 0.5, 0.75, 1.0, -0.2, -1.0)
LAWS = (("paper", False), ("option", True))


def run_case(scn: Scenario, percent: float, law: str, option: bool) -> dict[str, Any]:
    veh = scn.vehicle._replace(B=scn.vehicle.W * (1.0 + percent / 100.0))
    gains = scn.gains._replace(heave_compensation=option)
    t0 = time.perf_counter()
    r = simulate_inputs(scn, dataclasses.replace(inputs_of(scn), vehicle=veh, gains=gains))
    wall = time.perf_counter() - t0
    nearest = int(np.argmin(np.abs(r.log["t"] - r.t_cpa)))
    return {
        "percent": percent,
        "law": law,
        "net_buoyancy_N": veh.B - veh.W,
        "arrived": r.arrived,
        "t_arrival_s": r.t_arrival,
        "miss_m": r.cpa,
        "t_miss_s": r.t_cpa,
        "first_pass_m": math.nan if r.first_pass is None else r.first_pass,
        "path_length_m": r.path_length,
        "t_end_s": r.value("t_end"),
        "w_r_at_miss": float(r.log["w_r"][nearest]),
        "wall_s": wall,
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="paper_section6")
    ap.add_argument("--percent", type=float, nargs="+", default=list(PERCENT), help="net buoyancy, % of W")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="scenario override")
    ap.add_argument("--json", action="store_true", help="print the rows as JSON")
    args = ap.parse_args(argv)
    scn = load_scenario(args.scenario, overrides=args.set)
    rows = [run_case(scn, p, law, option) for p in args.percent for law, option in LAWS]
    if args.json:
        print(json.dumps(rows, indent=2))
        return 0
    radius = scn.get("scenario.arrival_radius")
    extra = f" ({', '.join(args.set)})" if args.set else ""
    print(
        f"scenario {args.scenario}{extra}: W = {scn.vehicle.W:g} N, B = W (1 + x); arrival radius "
        f"{radius:g} m, time limit {scn.get('scenario.duration'):g} s"
    )
    print("miss: true closest approach (run past the radius until the range grows, or to the limit)")
    print(
        f"{'x %':>6} {'net N':>7} {'law':>6} {'arrived':>7} {'t_arr s':>8} {'miss m':>7} {'1st pass m':>10} "
        f"{'t_miss s':>8} {'path m':>8} {'w_r m/s':>8}"
    )
    for r in rows:
        t_arr = f"{r['t_arrival_s']:.1f}" if r["t_arrival_s"] is not None else "-"
        print(
            f"{r['percent']:+6.2f} {r['net_buoyancy_N']:+7.1f} {r['law']:>6} {r['arrived']!s:>7} {t_arr:>8} "
            f"{r['miss_m']:7.3f} {r['first_pass_m']:10.3f} {r['t_miss_s']:8.1f} {r['path_length_m']:8.1f} "
            f"{r['w_r_at_miss']:+8.3f}"
        )
    figures = verdicts(rows, radius)
    print_figures(figures)
    return 0


def tolerated(rows: list[dict[str, Any]], law: str) -> float:
    """The largest swept buoyancy (x ≥ 0, %) up to which every swept case of ``law`` arrives."""
    best = 0.0
    for r in sorted((r for r in rows if r["law"] == law and r["percent"] >= 0), key=lambda r: r["percent"]):
        if not r["arrived"]:
            break
        best = r["percent"]
    return best


def verdicts(rows: list[dict[str, Any]], radius: float) -> list[dict[str, Any]]:
    """Figures: miss distance per buoyancy (option vs the paper's law) and the acceptance targets."""
    by = {(r["percent"], r["law"]): r for r in rows}
    out: list[dict[str, Any]] = []
    for p in sorted({r["percent"] for r in rows}):
        paper, option = by.get((p, "paper")), by.get((p, "option"))
        if paper is None or option is None:
            continue
        out.append(
            {
                "name": f"miss distance at {p:+g} % of W net buoyancy: option",
                "unit": "m",
                "median": option["miss_m"],
                "baseline": {"paper law": paper["miss_m"]},
                "note": f"arrives: option {option['arrived']}, paper law {paper['arrived']}; "
                f"first pass {option['first_pass_m']:.3g} m vs {paper['first_pass_m']:.3g} m",
            }
        )
    for p, law, label in (
        (0.2, "paper", "the paper's law"),
        (0.2, "option", "the option"),
        (1.0, "option", "the option"),
    ):
        r = by.get((p, law))
        if r is None:
            continue
        out.append(
            {
                "name": f"{p:g} % buoyant vehicle in the paper scenario arrives, with {label}",
                "unit": "m",
                "median": r["miss_m"],
                "target": f"arrives (miss <= {radius:g} m within the time limit)",
                "met": bool(r["arrived"]),
                "note": f"miss {r['miss_m']:.3f} m, first pass {r['first_pass_m']:.3f} m",
            }
        )
    for law in ("paper", "option"):
        out.append(
            {
                "name": f"largest swept net buoyancy that still arrives, {law}",
                "unit": "% of W",
                "median": tolerated(rows, law),
                "note": "every swept buoyant case up to this one arrives",
            }
        )
    return out


if __name__ == "__main__":
    sys.exit(main())
