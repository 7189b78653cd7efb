"""Robustness campaign (issue 5, item 7): the supervised controller under bad sensors, many runs.

Each run: the paper's vehicle, array and gains (``--set`` changes them); a random start 600–900 m
from the pinger (the paper's case is 838 m; ``--min-dist``/``--max-dist``) with a random heading; a
current of up to 1 m/s in a random direction (uniform on the sphere); timing noise up to 5 µs per
hydrophone; 1 % outlier pairs per ping; 10 % dropped pings; pings every second; in
30 % of the runs a 60 s loss of DVL bottom lock. The vehicle runs through
:func:`auv_homing_ros.core.supervised_run.run_supervised` (validation, robust fit, rotation between
pings, timeouts, fallback, overflight arrival; no range). Success: closest approach within 2 m, then
arrival declared. Prints a table and ``BENCH_JSON {...}``; runs are seeded (run i: seed i).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from typing import Any

import numpy as np


def one_run(
    i: int, min_dist: float = 600.0, max_dist: float = 900.0, extra: tuple[str, ...] = ()
) -> dict[str, Any]:
    from auv_homing_ros.core.scenario import load_scenario
    from auv_homing_ros.core.supervised_run import SensorFaults, run_supervised

    rng = np.random.default_rng(10_000 + i)
    pinger = np.array([500.0, 500.0, 500.0])
    u = rng.normal(size=3)
    u[2] = abs(u[2]) * 0.5  # start above or level with the pinger's depth band
    start = pinger - rng.uniform(min_dist, max_dist) * u / np.linalg.norm(u)
    c = rng.normal(size=3)
    current = rng.uniform(0.0, 1.0) * c / np.linalg.norm(c)
    noise = rng.uniform(0.0, 5e-6)
    overrides = [
        f"scenario.start_position=[{start[0]:.3f},{start[1]:.3f},{start[2]:.3f}]",
        f"scenario.start_rpy_deg=[0,0,{rng.uniform(-180.0, 180.0):.3f}]",
        f"scenario.current=[{current[0]:.4f},{current[1]:.4f},{current[2]:.4f}]",
        f"usbl.toa_noise_std={noise:.3e}",
        "usbl.ping_period=1.0",
        "scenario.duration=1800",
        *extra,
    ]
    loss = None
    if rng.random() < 0.3:
        t0 = rng.uniform(0.0, 100.0)
        loss = (t0, t0 + 60.0)
    faults = SensorFaults(outlier_rate=0.01, ping_dropout=0.10, bottom_lock_loss=loss)
    out = run_supervised(load_scenario("paper_section6", overrides), faults, seed=i)
    out.update(run=i, success=bool(out["arrived"] and out["cpa_m"] <= 2.0), bottom_lock_loss=loss is not None)
    out["current_m_s"] = float(np.linalg.norm(current))
    out["toa_noise_std"] = noise
    out["set"] = overrides
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=200)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--min-dist", type=float, default=600.0, help="closest start to the pinger [m]")
    ap.add_argument("--max-dist", type=float, default=900.0, help="farthest start from the pinger [m]")
    ap.add_argument(
        "--set", action="append", default=[], metavar="KEY=VALUE", help="scenario override for every run"
    )
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    results = []
    with ProcessPoolExecutor(args.workers) as pool:
        runs = range(args.runs)
        dists = [args.min_dist] * args.runs, [args.max_dist] * args.runs
        extra = [tuple(args.set)] * args.runs
        for n, r in enumerate(pool.map(one_run, runs, *dists, extra), 1):
            results.append(r)
            if n % 20 == 0 or n == args.runs:
                ok = sum(x["success"] for x in results)
                print(
                    f"  {n}/{args.runs} runs, {ok} successes, {time.perf_counter() - t0:.0f} s",
                    file=sys.stderr,
                )
    wall = time.perf_counter() - t0
    ok = [r for r in results if r["success"]]
    cpa = np.array([r["cpa_m"] for r in results])
    rate = len(ok) / len(results)
    loss = [r for r in results if r["bottom_lock_loss"]]
    print(
        f"Robustness campaign: {len(results)} runs in {wall:.0f} s ({args.workers} workers), "
        f"starts {args.min_dist:g}-{args.max_dist:g} m from the pinger"
        + (f"; --set {' '.join(args.set)}" if args.set else "")
    )
    print(f"{'success (CPA <= 2 m, then arrival declared)':48} {len(ok)}/{len(results)} = {100 * rate:.1f} %")
    print(f"{'  of which with a bottom-lock loss':48} {sum(r['success'] for r in loss)}/{len(loss)}")
    spread = f"{np.median(cpa):.3f} / {np.percentile(cpa, 95):.3f} / {cpa.max():.3f}"
    print(f"{'closest approach median / p95 / max [m]':48} {spread}")
    print(f"{'outlier pairs removed (all runs)':48} {sum(r['outlier_pairs'] for r in results)}")
    print(f"{'pings rejected whole (all runs)':48} {sum(r['rejected_pings'] for r in results)}")
    print(f"{'target: success in at least 99 % of runs':48} {'met' if rate >= 0.99 else 'NOT met'}")
    for r in results:
        if not r["success"]:
            print(f"  failed run {r['run']}: cpa {r['cpa_m']:.2f} m, arrived {r['arrived']}, {r['reason']}")
            print(f"    --set {' '.join(r['set'])}")
    figures = [
        {"name": "robustness campaign success rate", "unit": "%", "median": 100 * rate, "n": len(results),
         "target": ">= 99 %", "met": rate >= 0.99},
        {"name": "robustness campaign closest approach", "unit": "m", "median": float(np.median(cpa)),
         "p99": float(np.percentile(cpa, 99)), "max": float(cpa.max()), "n": len(results)},
    ]  # fmt: skip
    print("BENCH_JSON " + json.dumps({"figures": figures}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
