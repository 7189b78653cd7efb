"""Run every figure of the benchmark suite and judge it against its targets (``docs/benchmarks.md``)."""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from suite.campaign_figures import campaign_figures
from suite.core_figures import (
    batch_scaling,
    law_cost,
    python_baseline,
    single_run_rtf,
    step_breakdown,
)
from suite.external import carry_forward, measured_at, run_external
from suite.machine import describe_machine
from suite.quality import homing_quality

__all__ = ["Plan", "evaluate_targets", "external_targets", "run_suite"]


@dataclass(frozen=True)
class Plan:
    """How much to measure: repeats, loop lengths, horizons and the campaign's size."""

    rtf_repeats: int
    baseline_sim_s: float
    baseline_repeats: int
    law_repeats: int
    law_n_compiled: int
    law_n_python: int
    breakdown_n: int
    scaling_horizon_s: float
    scaling_repeats: int
    campaign_runs: int
    run_external: bool

    @classmethod
    def quick(cls) -> Plan:
        """About a minute on 2 cores: fewer repeats, short horizons, a 20-run campaign extrapolated."""
        return cls(3, 1.0, 2, 5, 20_000, 2_000, 20_000, 1.0, 3, 20, False)

    @classmethod
    def full(cls) -> Plan:
        """What BENCHMARKS.md should come from: the 1000-run campaign itself, more repeats."""
        return cls(7, 5.0, 3, 7, 200_000, 20_000, 100_000, 10.0, 3, 1000, True)


BATCH_SIZES = (1, 10, 100, 1000)
CAMPAIGN_TARGET_RUNS = 1000


def run_suite(
    root: Path,
    quick: bool,
    log: Callable[[str], None] | None = None,
    scripts: set[str] | None = None,
    previous: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """Measure everything; ``log`` gets one line per stage (stderr by default).

    ``scripts``: the ``benchmarks/`` scripts to run (None: all); the suite's own stages always run.
    ``previous``: an earlier run's results, whose measured scripts fill those not selected here
    (marked with that run's commit and date, see :func:`~suite.external.carry_forward`).
    """
    say = log or (lambda msg: print(msg, file=sys.stderr, flush=True))
    plan = Plan.quick() if quick else Plan.full()
    t_start = time.perf_counter()
    res: dict[str, Any] = {
        "date_utc": datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC"),
        "mode": "quick" if quick else ("full" if scripts is None else "full, selected scripts"),
        "plan": plan.__dict__,
        "machine": describe_machine(root),
        "scripts_selected": None if scripts is None else sorted(scripts),
    }
    workers = max(1, min(os.cpu_count() or 1, 2 if quick else (os.cpu_count() or 1)))
    stages: list[tuple[str, Callable[[], Any]]] = [
        ("single_run", lambda: single_run_rtf(plan.rtf_repeats)),
        (
            "python_baseline",
            lambda: python_baseline(
                plan.baseline_sim_s, plan.baseline_repeats, res["single_run"]["sim_seconds"]
            ),
        ),
        ("law", lambda: law_cost(plan.law_repeats, plan.law_n_compiled, plan.law_n_python)),
        ("step_breakdown", lambda: step_breakdown(plan.law_repeats, plan.breakdown_n)),
        ("batch_scaling", lambda: batch_scaling(BATCH_SIZES, plan.scaling_horizon_s, plan.scaling_repeats)),
        ("campaign", lambda: campaign_figures(plan.campaign_runs, workers, CAMPAIGN_TARGET_RUNS)),
        ("quality", homing_quality),
        ("external", lambda: run_external(root, quick=not plan.run_external, only=scripts, log=say)),
    ]
    for name, fn in stages:
        say(f"bench: {name} ...")
        t0 = time.perf_counter()
        res[name] = fn()
        say(f"bench: {name} done in {time.perf_counter() - t0:.1f} s")
    res["suite_wall_s"] = time.perf_counter() - t_start
    res["scripts_carried"] = carry_forward(res["external"], previous) if previous else []
    res["targets"] = evaluate_targets(res)
    return res


def _row(figure: str, target: str, measured: str, ok: bool | None) -> dict[str, Any]:
    return {
        "figure": figure,
        "target": target,
        "measured": measured,
        "verdict": "n/a" if ok is None else ("met" if ok else "not met"),
    }


def evaluate_targets(res: dict[str, Any]) -> list[dict[str, Any]]:
    """One row per target: the measured value (median), the target, met / not met.

    The suite's targets, then every figure of a ``benchmarks/`` script that states a target and
    whether it was met (the robustness campaign's success rate, the between-pings comparisons).
    """
    rtf = res["single_run"]["rtf"]["median"]
    rtf_cpu = res["single_run"]["rtf_cpu"]["median"]
    rows = [
        _row(
            "single paper-scenario run, real-time factor (wall clock)",
            ">= 1000x",
            f"{rtf:,.0f}x (per CPU second: {rtf_cpu:,.0f}x)",
            rtf >= 1000,
        )
    ]
    single = res["single_run"]
    step_us = single["wall_s"]["median"] / (single["sim_seconds"] / 0.01) * 1e6  # the paper's dt: 10 ms
    rows.append(_row("single paper-scenario run, RTF (step cost)", ">= 7000x", f"{rtf:,.0f}x", rtf >= 7000))
    step = f"{step_us:.2f} µs"
    rows.append(_row("one paper-scenario step, single run (wall / steps)", "<= 1 µs", step, step_us <= 1))

    cost: dict[int, list[float]] = {}
    for row in res["batch_scaling"]["rows"]:
        if row["kind"].startswith("batched"):
            cost.setdefault(row["batch"], []).append(row["cost_per_run_ms"]["median"])
    small, large = min(cost), max(cost)
    c_small, c_large = min(cost[small]), min(cost[large])
    rows.append(
        _row(
            f"batched cost per run falls with the batch size (best kernel, batch {small} -> {large})",
            "falls",
            f"{c_small:.2f} ms -> {c_large:.2f} ms per run",
            c_large < c_small,
        )
    )

    camp = res["campaign"]
    if "error" in camp:
        rows.append(_row("1000-run paper-scenario campaign", "<= 40 s", camp["error"], False))
        rows.append(_row("peak memory of a 1000-run campaign", "<= 1 GiB", "-", False))
    else:
        how = (
            f"extrapolated linearly from {camp['runs']} runs, worker start-up included: an overestimate"
            if camp["extrapolated"]
            else "measured"
        )
        wall = camp["wall_s_for_target_runs"]
        free = camp["free_cores_estimate_s_for_target_runs"]
        rows.append(
            _row(
                f"1000-run paper-scenario campaign, {camp['workers']} worker processes",
                "<= 40 s",
                f"{wall:.1f} s ({how}; with free cores ~{free:.0f} s, an estimate)",
                wall <= 40,
            )
        )
        mem = camp["total_peak_rss_mib"]
        mhow = f"measured on {camp['runs']} runs" if camp["extrapolated"] else "measured"
        rows.append(
            _row(
                "peak memory of the campaign (RSS: main + workers x largest worker)",
                "<= 1 GiB",
                f"{mem:.0f} MiB ({mhow})",
                mem <= 1024,
            )
        )

    law = res["law"]
    for key, label in (
        ("python_compute_us", "HomingController.compute called from Python"),
        ("compiled_loop_us", "compiled homing_law in a compiled loop"),
    ):
        us = law[key]["median"]
        rows.append(_row(f"control law, {label}", "<= 20 µs", f"{us:.2f} µs", us <= 20))
    us = law["python_compute_us"]["median"]
    rows.append(_row("the node path not slowed: compute from Python", "<= 10 µs", f"{us:.2f} µs", us <= 10))

    q = res["quality"]
    v, iv = q["section_v"], q["section_iv_baseline"]
    rows.append(
        _row(
            "paper scenario: Section V path shorter than the Section IV baseline's",
            "shorter",
            f"{v['path_over_straight']:.4f} vs {iv['path_over_straight']:.4f} x the straight distance",
            bool(q["section_v_shorter_path"]),
        )
    )
    return rows + external_targets(res["external"])


def external_targets(external: dict[str, Any]) -> list[dict[str, Any]]:
    """Rows of the targets table for the ``benchmarks/`` scripts (:func:`run_external`'s result).

    One row per figure that states a ``target`` and whether it was ``met``; a script without any
    gets one "reported" row with its status.
    """
    rows = []
    for script, entry in external.items():
        targeted = [f for f in entry.get("figures", []) if "target" in f and "met" in f]
        origin = measured_at(entry)
        where = f"{script}, measured at {origin}" if origin else script
        for f in targeted:
            value = f.get("median")
            shown = f"{value:.4g} {f.get('unit', '')}".strip() if isinstance(value, int | float) else "—"
            rows.append(_row(f"{f['name']} ({where})", str(f["target"]), shown, bool(f["met"])))
        if not targeted:
            rows.append(_row(f"figures of {where}", "reported (no numeric target)", entry["status"], None))
    return rows
