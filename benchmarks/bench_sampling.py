"""AHRS rate against the sampled-data bound K3·T < 2: where the paper scenario stops homing.

Runs the paper's Section VI scenario (config/scenarios/paper_section6.yaml: K3 = diag(40, 40),
DVL and pings every 10 ms) with the AHRS period T swept from 10 ms to 200 ms (100 → 5 Hz). The law
is evaluated on every AHRS sample and its command held until the next (the simulation's
``ahrs_every``). Per rate it prints whether the USBL array centre arrives within the arrival radius
before the time limit, the miss distance (true closest approach: the run goes on to the
overflight), the largest pitch or yaw rate (a loop gone unstable shows there first; the run's
``peak_rate``), and the bound's prediction from
``auv_homing_ros.core.sampling``: K3·T, the margin 2 − K3·T, and the damped recursion
λ = 1 − K3 (1 − e^{−aT})/a with a = M_q/J_yy (|λ| < 1: stable).

A run *homes* when it arrives with its pitch and yaw rates within :data:`RATE_FACTOR` times those
of the fastest swept rate: an unstable z3 loop can settle into a bounded limit cycle of tens of
degrees per second and still stumble into the arrival radius, late. The script bisects, with a
1 ms step (and a 1 ms integration step there), the longest period that homes and the longest that
arrives at all. Usage::

    python benchmarks/bench_sampling.py [--scenario NAME] [--periods-ms 10 20 ...] [--set KEY=VALUE] [--json]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
import time
from collections.abc import Callable
from typing import Any

from suite.external import print_figures

from auv_homing_ros.core.sampling import LIMIT, sampling_margins
from auv_homing_ros.settings.scenario import Scenario, load_scenario
from auv_homing_ros.simulation.run import inputs_of, settings_of, simulate_inputs

#: AHRS periods swept [ms]: 100, 50, 33.3, 25, 20, 16.7, 14.3, 12.5, 10, 6.7, 5 Hz.
PERIODS_MS = (10, 20, 30, 40, 50, 60, 70, 80, 100, 150, 200)
#: Step of the bisection of a measured boundary [s] (also the integration step there).
FINE_S = 0.001
#: A run homes if it arrives with max |q|, |r| within this factor of the fastest swept rate's run.
RATE_FACTOR = 5.0

Row = dict[str, Any]


def damped_lambda(K: float, a: float, T: float) -> float:
    """λ of the sampled loop ż = −a z + u with the law's held u (see core/sampling.py)."""
    return 1.0 - K * (T if a == 0 else (1.0 - math.exp(-a * T)) / a)


def damped_limit(K: float, a: float) -> float:
    """The period [s] where the damped recursion reaches λ = −1 (bisection on T)."""
    lo, hi = 0.0, 10.0 * LIMIT / K
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if damped_lambda(K, a, mid) > -1.0 else (lo, mid)
    return 0.5 * (lo + hi)


def loop_damping(scn: Scenario) -> float:
    """a = min(M_q/J_yy, N_r/J_zz) [1/s]: the linear rate damping of the z3 loops."""
    veh = scn.vehicle
    return float(min(veh.Dw_lin[1] / veh.J[1], veh.Dw_lin[2] / veh.J[2]))


def run_case(scn: Scenario, period: float, dt: float) -> Row:
    """The scenario with the AHRS (and control) period ``period`` [s], integrated at ``dt`` [s]."""
    base = settings_of(scn)
    cfg = base._replace(
        dt=dt,
        n_steps=math.ceil(base.n_steps * base.dt / dt),
        ahrs_every=max(1, round(period / dt)),
        dvl_every=max(1, round(base.dvl_every * base.dt / dt)),
        ping_every=max(1, round(base.ping_every * base.dt / dt)),
        log_every=max(1, round(base.log_every * base.dt / dt)),
    )
    t0 = time.perf_counter()
    r = simulate_inputs(scn, dataclasses.replace(inputs_of(scn), cfg=cfg))
    wall = time.perf_counter() - t0
    T = cfg.ahrs_every * dt
    K3 = float(max(scn.gains.K3))
    z3 = sampling_margins(scn.gains.K3, scn.gains.k2, T, base.dvl_every * base.dt)[0]
    return {
        "period_s": T,
        "rate_hz": 1.0 / T,
        "dt_s": dt,
        "K3T": K3 * T,
        "margin": z3.margin,
        "bound_ok": bool(z3.ok),
        "lambda": damped_lambda(K3, loop_damping(scn), T),
        "arrived": r.arrived,
        "t_arrival_s": r.t_arrival,
        "miss_m": r.cpa,
        "max_rate": r.value("peak_rate"),
        "diverged": r.end == "diverged",
        "t_end_s": r.value("t_end"),
        "wall_s": wall,
    }


def boundary(scn: Scenario, rows: list[Row], passes: Callable[[Row], bool]) -> tuple[list[Row], float, float]:
    """(new rows, good, bad): the longest period that ``passes`` before the first that fails, bisected
    to :data:`FINE_S`; NaN where the sweep does not bracket it."""
    good = bad = math.nan
    for r in sorted(rows, key=lambda r: r["period_s"]):
        if passes(r):
            good = r["period_s"]
        else:
            bad = r["period_s"]
            break
    new: list[Row] = []
    if math.isnan(good) or math.isnan(bad):
        return new, good, bad
    while bad - good > FINE_S * 1.5:
        mid = round((good + bad) / 2 / FINE_S) * FINE_S
        if mid in (good, bad):
            break
        row = run_case(scn, mid, FINE_S)
        new.append(row)
        good, bad = (mid, bad) if passes(row) else (good, mid)
    return new, good, bad


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="paper_section6")
    ap.add_argument("--periods-ms", type=float, nargs="+", default=list(PERIODS_MS))
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="scenario override")
    ap.add_argument("--json", action="store_true", help="print the rows as JSON")
    args = ap.parse_args(argv)
    scn = load_scenario(args.scenario, overrides=args.set)
    dt = settings_of(scn).dt
    rows = [run_case(scn, p / 1000.0, dt) for p in sorted(args.periods_ms)]
    rate_limit = RATE_FACTOR * rows[0]["max_rate"]

    def homes(r: Row) -> bool:
        return bool(r["arrived"]) and r["max_rate"] <= rate_limit

    def arrives(r: Row) -> bool:
        return bool(r["arrived"])

    fine_h, home_good, home_bad = boundary(scn, rows, homes)
    fine_a, arr_good, arr_bad = boundary(scn, rows + fine_h, arrives)
    every = sorted(rows + fine_h + fine_a, key=lambda r: r["period_s"])
    for r in every:
        r["homes"] = homes(r)
    if args.json:
        found = {"homes_s": [home_good, home_bad], "arrives_s": [arr_good, arr_bad]}
        print(json.dumps({"rows": every, **found}, indent=2))
        return 0
    K3 = float(max(scn.gains.K3))
    a = loop_damping(scn)
    damped_T = damped_limit(K3, a)
    extra = f" ({', '.join(args.set)})" if args.set else ""
    print(
        f"scenario {args.scenario}{extra}: K3 = {K3:g} 1/s, DVL and pings as the scenario's. Bound K3·T < "
        f"{LIMIT:g}: T < {LIMIT / K3 * 1000:.1f} ms ({K3 / LIMIT:.1f} Hz); damped (a = M_q/J_yy = "
        f"{a:.3g} 1/s) |λ| < 1: T < {damped_T * 1000:.1f} ms ({1 / damped_T:.1f} Hz)"
    )
    print(
        f"homes: arrives with max |q|, |r| <= {rate_limit:.3g} rad/s ({RATE_FACTOR:g} x the "
        f"{rows[0]['rate_hz']:.3g} Hz run's)"
    )
    print(
        f"{'T ms':>6} {'AHRS Hz':>7} {'dt ms':>5} {'K3·T':>5} {'margin':>6} {'bound':>8} {'λ':>7} "
        f"{'arrived':>7} {'homes':>5} {'t_arr s':>8} {'miss m':>8} {'max|q,r|':>9}"
    )
    for r in every:
        t_arr = f"{r['t_arrival_s']:.1f}" if r["t_arrival_s"] is not None else "-"
        print(
            f"{r['period_s'] * 1000:6.1f} {r['rate_hz']:7.2f} {r['dt_s'] * 1000:5.1f} {r['K3T']:5.2f} "
            f"{r['margin']:+6.2f} {'within' if r['bound_ok'] else 'BEYOND':>8} {r['lambda']:+7.3f} "
            f"{r['arrived']!s:>7} {r['homes']!s:>5} {t_arr:>8} {r['miss_m']:8.3f} {r['max_rate']:9.3g}"
            + ("  (diverged)" if r["diverged"] else "")
        )
    print(
        f"measured: homes at T = {home_good * 1000:.0f} ms, not at {home_bad * 1000:.0f} ms; "
        f"arrives at {arr_good * 1000:.0f} ms, not at {arr_bad * 1000:.0f} ms"
    )
    figures = verdicts(every, (home_good, home_bad), (arr_good, arr_bad), K3, damped_T)
    print_figures(figures)
    return 0


def verdicts(
    rows: list[Row], homes: tuple[float, float], arrives: tuple[float, float], K3: float, damped_T: float
) -> list[Row]:
    """Figures: the measured boundaries beside the bound's, and whether the bound is safe and sharp."""
    bound_ms = LIMIT / K3 * 1000
    out: list[Row] = []
    for what, (good, bad), targeted in (("homes", homes, True), ("arrives at all", arrives, False)):
        figure: Row = {
            "name": f"longest AHRS period at which the paper scenario {what} (measured)",
            "unit": "ms",
            "median": round(good * 1000, 6),
            "baseline": {"bound 2/K3": bound_ms, "damped |λ| = 1": damped_T * 1000},
            "note": f"{what} at {good * 1000:.0f} ms, not at {bad * 1000:.0f} ms; "
            f"bound {bound_ms:.0f} ms, damped recursion {damped_T * 1000:.1f} ms",
        }
        if targeted:
            figure["target"] = f">= {bound_ms:g} ms (the bound K3·T < 2 is safe)"
            figure["met"] = bool(good >= bound_ms / 1000 * (1 - 1e-9))
        out.append(figure)
    within = [r for r in rows if r["bound_ok"]]
    beyond = sorted((r for r in rows if r["lambda"] < -1.0), key=lambda r: -r["rate_hz"])
    out.append(
        {
            "name": "swept AHRS rates within the bound (K3·T < 2) that home",
            "unit": "runs",
            "median": sum(r["homes"] for r in within),
            "target": f"all {len(within)}",
            "met": all(r["homes"] for r in within),
            "note": ", ".join(f"{r['rate_hz']:.3g} Hz" for r in within),
        }
    )
    out.append(
        {
            "name": "swept AHRS rates beyond the damped recursion's limit (|λ| > 1) that home",
            "unit": "runs",
            "median": sum(r["homes"] for r in beyond),
            "target": "none",
            "met": not any(r["homes"] for r in beyond),
            "note": f"{len(beyond)} rates from {beyond[0]['rate_hz']:.3g} Hz down"
            if beyond
            else "none swept",
        }
    )
    return out


if __name__ == "__main__":
    sys.exit(main())
