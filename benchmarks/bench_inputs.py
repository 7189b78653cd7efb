"""Direction inputs: a commercial USBL's fix against the array's TDOAs, and latency compensation.

Two measurements, both through :func:`auv_homing_ros.simulation.supervised.run_supervised` (the
controller node's supervisor, with the input path of ``usbl.direction_source``):

1. **Latency compensation.** The paper scenario fed by a commercial-style USBL (device ``angles``:
   bearing and elevation with 1° noise, one fix a second, delivered 0.3 s after its ping and stamped
   with it), with ``usbl.latency_compensation`` on and off; and the same without angle noise from a
   start heading 120° off the pinger (the vehicle turns, so the attitude changes between a ping and
   its fix). Figures: closest approach, arrival time and the RMS error of the law's direction
   against the truth (farther than ``ERROR_RANGE`` from the pinger), over the run and over the
   commands at a body rate above ``TURN_RATE`` (where latency turns into error). Both pairs run
   through the three ROS nodes too (``auv-homing sil --record``; ``--no-sil`` skips it): the
   direction the controller used at each command is the one ``auv-homing rerun`` recomputes from
   the log (its identity with the logged wrench is checked), against ``sim/ground_truth``. Then
   the two noisy cases over ``--seeds`` seeds (the same noise on and off): the paired difference of
   the turning error, its standard error and how many seeds compensation off was worse in.
2. **Monte Carlo** (``--runs``, default 200, seeds 0..): random starts 600–900 m from the pinger with a
   random heading and a current of up to 1 m/s in a random direction; each run twice on the same
   start, with the TDOA source (the array's arrivals, the scenario's timing noise) and with the
   direction source fed by the commercial USBL above, both at one ping a second. The law's settings
   are those of ``config/controller_robust.yaml`` (as in ``bench_robustness.py``: the paper's K1 is
   too slow from a random heading). Success: closest approach within 2 m, then arrival declared.

Prints tables and ``BENCH_JSON {...}``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np
from bench_robustness import onboard_settings

from auv_homing_ros.core.geometry import rot_from_quat
from auv_homing_ros.log.reader import LogReader
from auv_homing_ros.log.rerun import rerun_streams
from auv_homing_ros.log.streams import find_topics, read_streams
from auv_homing_ros.settings.scenario import load_scenario
from auv_homing_ros.simulation.run import truth_of
from auv_homing_ros.simulation.supervised import ERROR_RANGE, TURN_RATE, direction_error_deg, run_supervised

#: One ping a second, rotated between pings (the onboard controller's default).
PINGS = ("usbl.ping_period=1.0", "usbl.between_pings=rotate")
#: A commercial-style USBL: bearing and elevation with 1° noise, its fix 0.3 s after the ping.
COMMERCIAL = (
    "usbl.device=angles",
    "usbl.direction_source=direction",
    "usbl.angle_noise_std_deg=1.0",
    "usbl.fix_latency=0.3",
)
NO_COMPENSATION = ("usbl.latency_compensation=false",)
TURNING_START = ("scenario.start_rpy_deg=[0,0,120]",)
TURNING = (*TURNING_START, "usbl.angle_noise_std_deg=0.0")
#: The SIL pairs run to the overflight (a 5 cm arrival radius) within the paper scenario's time.
SIL_RUN = ("scenario.arrival_radius=0.05", "scenario.duration=760.0")
SOURCES = {"tdoa": (), "direction": COMMERCIAL}


def _supervised(
    sets: tuple[str, ...], onboard: dict[str, Any] | None = None, seed: int = 0
) -> dict[str, Any]:
    out = run_supervised(load_scenario("paper_section6", [*PINGS, *sets], onboard or {}), seed=seed)
    out["success"] = bool(out["arrived"] and out["cpa_m"] <= 2.0)
    return out


def _sil(sets: tuple[str, ...], log: Path) -> dict[str, Any]:
    argv = [
        "auv-homing",
        "sil",
        "paper_section6",
        "--json",
        "--record",
        str(log),
        "--domain-id",
        os.environ.get("ROS_DOMAIN_ID", "63"),
    ]
    for s in (*PINGS, *sets):
        argv += ["--set", s]
    proc = subprocess.run(argv, capture_output=True, text=True, check=False, timeout=3600)
    if proc.returncode != 0:
        raise SystemExit(f"auv-homing sil failed ({proc.returncode}): {proc.stderr[-2000:]}")
    out = dict(json.loads(proc.stdout.strip().splitlines()[-1]))
    out.update(_sil_direction_error(log, (*PINGS, *sets)))
    return out


def _sil_direction_error(log: Path, sets: tuple[str, ...]) -> dict[str, Any]:
    """The RMS error [deg] of the direction the controller used, from the SIL log ``log``.

    The commands are re-run from the log (``auv-homing rerun``'s replay, with the run's ``sets``);
    the direction of each re-run command that equals the logged one (1e-9 of the axis' range on
    every axis) is compared with the true one at its stamp (``sim/ground_truth``), farther than
    ``ERROR_RANGE`` from the pinger, as in the supervised run. A command the re-run does not
    reproduce (a fix the controller received after the AHRS sample of its step) is left out and
    counted; more than 1 % of them stops the benchmark.
    """
    with LogReader(log) as reader:
        topics = find_topics(reader)
        streams = read_streams(reader, topics, None)
    result = rerun_streams(log, topics, streams, overrides=sets)
    scale = np.max(np.abs(result.logged), axis=0)
    off = np.max(np.abs(result.recomputed - result.logged) / np.where(scale > 0, scale, 1.0), axis=1)
    same = off <= 1e-9
    unverified = int(np.sum(~same))
    if unverified > 0.01 * same.size:
        raise SystemExit(
            f"{log}: the re-run differs from the logged wrench at {unverified} of {same.size} commands"
        )
    truth = truth_of(load_scenario("paper_section6", list(sets)))
    poses = {round(o.stamp * 1e9): o for _, o in streams.truth}
    turn_rate = np.radians(TURN_RATE)
    err2: list[float] = []
    turn2: list[float] = []
    for stamp, d, ok in zip(result.stamp_s, result.d, same, strict=True):
        pose = poses.get(round(stamp * 1e9))
        if not ok or pose is None or not np.all(np.isfinite(d)):
            continue
        R = rot_from_quat(pose.q)
        to_pinger = truth.pinger - (pose.p + R @ truth.offset)
        if float(np.linalg.norm(to_pinger)) <= ERROR_RANGE:
            continue
        e2 = direction_error_deg(d, R.T @ to_pinger) ** 2
        err2.append(e2)
        if float(np.linalg.norm(pose.omega)) > turn_rate:
            turn2.append(e2)
    if not err2:
        raise SystemExit(f"{log}: no command with a ground-truth pose of its stamp")
    return {
        "direction_error_rms_deg": float(np.sqrt(np.mean(err2))),
        "direction_error_rms_turning_deg": float(np.sqrt(np.mean(turn2))) if turn2 else float("nan"),
        "turning_commands": len(turn2),
        "compared_commands": len(err2),
        "unverified_commands": unverified,
    }


def one_run(i: int, source: str, onboard: dict[str, Any]) -> dict[str, Any]:
    """Run ``i`` of the Monte Carlo with ``source``: the start and current depend on ``i`` only."""
    rng = np.random.default_rng(20_000 + i)
    pinger = np.array([500.0, 500.0, 500.0])
    u = rng.normal(size=3)
    u[2] = abs(u[2]) * 0.5  # start above or level with the pinger's depth band
    start = pinger - rng.uniform(600.0, 900.0) * u / np.linalg.norm(u)
    c = rng.normal(size=3)
    current = rng.uniform(0.0, 1.0) * c / np.linalg.norm(c)
    sets = (
        f"scenario.start_position=[{start[0]:.3f},{start[1]:.3f},{start[2]:.3f}]",
        f"scenario.start_rpy_deg=[0,0,{rng.uniform(-180.0, 180.0):.3f}]",
        f"scenario.current=[{current[0]:.4f},{current[1]:.4f},{current[2]:.4f}]",
        "scenario.duration=1800",
        *SOURCES[source],
    )
    out = _supervised(sets, onboard, seed=i)
    out.update(run=i, source=source, set=list(sets))
    return out


#: The two direction-error columns: over the run, and while turning.
ERRORS = {"": "direction_error_rms_deg", " while turning": "direction_error_rms_turning_deg"}


def _row(name: str, r: dict[str, Any]) -> str:
    t = r.get("t_arrival_s")
    errs = " ".join(f"{r.get(k, float('nan')):10.3f}" for k in ERRORS.values())
    t_s = t if t is not None else float("nan")
    return f"  {name:52} {r['cpa_m']:9.3f} {t_s:10.1f} {errs}  {r.get('turning_commands', 0):8d}"


def _paired_run(seed: int, extra: tuple[str, ...], comp: str) -> dict[str, Any]:
    return _supervised((*COMMERCIAL, *extra, *(NO_COMPENSATION if comp == "off" else ())), seed=seed)


def paired_seeds(seeds: int, workers: int) -> list[dict[str, Any]]:
    """Compensation off minus on, per seed (the same noise and faults), for the two noisy cases.

    Returns one figure per case: the mean over ``seeds`` of the paired difference of the turning
    error RMS [deg], its standard error and the number of seeds where compensation off was worse.
    """
    cases = (("1 deg noise", ()), ("1 deg noise, start heading 120 deg off", TURNING_START))
    jobs = [(seed, extra, comp) for _, extra in cases for seed in range(seeds) for comp in ("on", "off")]
    with ProcessPoolExecutor(workers) as pool:
        runs = list(pool.map(_paired_run, *zip(*jobs, strict=True)))
    figures = []
    key = ERRORS[" while turning"]
    print(f"Paired over seeds 0-{seeds - 1} (each seed: the same noise, compensation on and off)")
    print(f"  {'case':52} {'off - on, turning RMS [deg]':>30} {'off worse':>10}")
    for c, (label, _) in enumerate(cases):
        block = runs[c * 2 * seeds : (c + 1) * 2 * seeds]
        diff = np.array([block[2 * i + 1][key] - block[2 * i][key] for i in range(seeds)])
        mean = float(np.mean(diff))
        se = float(np.std(diff, ddof=1) / np.sqrt(seeds)) if seeds > 1 else math.nan
        worse = int(np.sum(diff > 0))
        print(f"  {label:52} {mean:16.3f} +- {se:.3f} (s.e.) {worse:6d} of {seeds}")
        note = f"mean {mean:.3f} +- {se:.3f} (s.e.); off worse in {worse} of {seeds} seeds"
        name = f"turning direction error RMS, compensation off minus on, {label}"
        median = float(np.median(diff))
        figures.append({"name": name, "unit": "deg", "median": median, "n": seeds, "note": note})
    return figures


def _pair_figures(label: str, pair: dict[str, dict[str, Any]]) -> list[dict[str, Any]]:
    """The direction-error figures of one on/off pair, compensation off as the baseline."""
    return [
        {"name": f"direction error RMS{what}, {label}, latency compensation on", "unit": "deg",
         "median": pair["on"][key], "baseline": pair["off"][key], "baseline_name": "compensation off"}
        for what, key in ERRORS.items()
    ]  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=200, help="Monte Carlo runs per source (0: none)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--seeds", type=int, default=10, help="seeds of the paired on/off comparison (0: none)")
    ap.add_argument("--no-sil", dest="sil", action="store_false", help="skip the latency pair through SIL")
    args = ap.parse_args(argv)
    figures: list[dict[str, Any]] = []

    print("Latency compensation (supervised run, paper scenario, commercial USBL 1 Hz, 0.3 s latency)")
    print(
        f"  {'case':52} {'CPA [m]':>9} {'t_arr [s]':>10} {'d error RMS [deg]':>21}  {'turning'}\n"
        f"  {'':52} {'':>9} {'':>10} {'run':>10} {'turning':>10}  commands\n"
        f"  (the error farther than {ERROR_RANGE:g} m from the pinger; turning: body rate above "
        f"{TURN_RATE:g} deg/s)"
    )
    cases = (("1 deg noise", ()), ("1 deg noise, start heading 120 deg off", TURNING_START),
             ("no noise, start heading 120 deg off", TURNING))  # fmt: skip
    for label, extra in cases:
        pair: dict[str, dict[str, Any]] = {}
        for comp, more in (("on", ()), ("off", NO_COMPENSATION)):
            pair[comp] = r = _supervised((*COMMERCIAL, *extra, *more))
            print(_row(f"{label}, compensation {comp}", r))
        figures += _pair_figures(label, pair)
    if args.sil:
        print("Latency compensation through SIL (auv-homing sil paper_section6, the same USBL; the law's")
        print("direction re-run from each log, against sim/ground_truth)")
        with tempfile.TemporaryDirectory(prefix="bench_inputs_") as tmp:
            for label, extra in cases[:2]:
                pair = {}
                for comp, more in (("on", ()), ("off", NO_COMPENSATION)):
                    sets = (*COMMERCIAL, *extra, *SIL_RUN, *more)
                    pair[comp] = sil = _sil(sets, Path(tmp) / f"sil_{len(figures)}_{comp}.mcap")
                    print(_row(f"SIL, {label}, compensation {comp}", sil))
                    figures.append({"name": f"SIL closest approach, {label}, latency compensation {comp}",
                                    "unit": "m", "median": float(sil["cpa_m"])})  # fmt: skip
                figures += _pair_figures(f"SIL, {label}", pair)

    if args.seeds:
        figures += paired_seeds(args.seeds, args.workers)
    if args.runs == 0:
        print("BENCH_JSON " + json.dumps({"figures": figures}))
        return 0
    onboard = onboard_settings()
    t0 = time.perf_counter()
    results: dict[str, list[dict[str, Any]]] = {s: [] for s in SOURCES}
    jobs = [(i, s) for i in range(args.runs) for s in SOURCES]
    with ProcessPoolExecutor(args.workers) as pool:
        futures = pool.map(one_run, [i for i, _ in jobs], [s for _, s in jobs], [onboard] * len(jobs))
        for n, r in enumerate(futures, 1):
            results[r["source"]].append(r)
            if n % 40 == 0 or n == len(jobs):
                print(f"  {n}/{len(jobs)} runs, {time.perf_counter() - t0:.0f} s", file=sys.stderr)
    wall = time.perf_counter() - t0
    print(
        f"Monte Carlo: {args.runs} starts (seeds 0-{args.runs - 1}), each with both sources, in {wall:.0f} s "
        f"({args.workers} workers); settings of config/controller_robust.yaml, 1 ping/s"
    )
    print(f"  {'source':40} {'success':>9} {'CPA median':>11} {'p95':>8} {'max [m]':>8} {'non-finite':>10}")
    for source, rs in results.items():
        cpa = np.array([r["cpa_m"] for r in rs])
        ok = sum(r["success"] for r in rs)
        bad = sum(r["nonfinite_commands"] for r in rs)
        what = "tdoa (array arrivals)" if source == "tdoa" else "direction (angles, 1 deg, 0.3 s latency)"
        print(
            f"  {what:40} {ok:4d}/{len(rs):<4d} {np.median(cpa):11.3f} {np.percentile(cpa, 95):8.3f} "
            f"{cpa.max():8.3f} {bad:10d}"
        )
        for r in rs:
            if not r["success"]:
                print(f"    failed run {r['run']} ({source}): cpa {r['cpa_m']:.2f} m, {r['reason']}")
        figures.append({"name": f"Monte Carlo success rate, {source} source", "unit": "%",
                        "median": 100.0 * ok / len(rs), "n": len(rs)})  # fmt: skip
        figures.append({"name": f"Monte Carlo closest approach, {source} source", "unit": "m",
                        "median": float(np.median(cpa)), "p99": float(np.percentile(cpa, 99)),
                        "max": float(cpa.max()), "n": len(rs)})  # fmt: skip
    print("BENCH_JSON " + json.dumps({"figures": figures}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
