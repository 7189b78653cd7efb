"""Gain tuning: a seeded global search over the law's log-gains for the best campaign objective.

The search (scipy's differential evolution, :func:`tune`) varies log10 of k12, k13 (K1), k2 and
k31, k32 (K3) within ``decades`` of the start gains, below the registry's upper bounds and below
``SAMPLED_FRACTION`` of the sampled-data bound K·T < 2 (K3 with the scenario's AHRS period, k2
with its DVL period). Every candidate runs the same campaign (one seed: the same starts, currents
and noise for all, common random numbers), scored by :func:`score`.
"""

from __future__ import annotations

import math
import multiprocessing
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.optimize import differential_evolution

from auv_homing_ros.campaign.execution import run_campaign, usable_cores
from auv_homing_ros.campaign.results import CampaignResult
from auv_homing_ros.campaign.spec import make_campaign
from auv_homing_ros.core.control import ControlGains
from auv_homing_ros.core.sampling import LIMIT
from auv_homing_ros.settings.param_files import yaml_value
from auv_homing_ros.settings.registry import setting
from auv_homing_ros.settings.sampling import sensor_steps
from auv_homing_ros.settings.scenario import Scenario, load_scenario

__all__ = [
    "DIMENSIONS",
    "INFEASIBLE",
    "SAMPLED_FRACTION",
    "Evaluation",
    "Gains",
    "Problem",
    "Task",
    "TuneResult",
    "evaluate",
    "evaluate_all",
    "score",
    "search_bounds",
    "tune",
]

#: The objective of a campaign that misses a constraint starts here: any feasible one is better.
INFEASIBLE = 1000.0
#: The tuned dimensions, each the log10 of one number of a law gain: (setting, index or None).
DIMENSIONS = (("K1", 1), ("K1", 2), ("k2", None), ("K3", 0), ("K3", 1))
#: The search stays below this fraction of the sampled-data bound (K·T ≤ 1 of K·T < 2).
SAMPLED_FRACTION = 0.5


@dataclass(frozen=True)
class Gains:
    """The tuned law gains: diag(K1) (3 numbers, k11 unused), k2 and diag(K3) [1/s]."""

    K1: tuple[float, float, float]
    k2: float
    K3: tuple[float, float]

    @classmethod
    def of(cls, gains: ControlGains | dict[str, Any]) -> Gains:
        """The gains of a scenario's :class:`ControlGains` or of a mapping ``{"K1": ..., ...}``."""
        values = gains if isinstance(gains, dict) else gains._asdict()
        k1, k3 = [float(x) for x in values["K1"]], [float(x) for x in values["K3"]]
        return cls((k1[0], k1[1], k1[2]), float(values["k2"]), (k3[0], k3[1]))

    @classmethod
    def from_log(cls, x: Sequence[float] | np.ndarray, k11: float = 0.0) -> Gains:
        """The gains of a point of the search (log10 of :data:`DIMENSIONS`); ``k11`` as given."""
        g = [float(10.0**v) for v in x]
        return cls((k11, g[0], g[1]), g[2], (g[3], g[4]))

    def log(self) -> np.ndarray:
        """log10 of :data:`DIMENSIONS`, (5,)."""
        return np.log10([self.K1[1], self.K1[2], self.k2, self.K3[0], self.K3[1]])

    def values(self) -> dict[str, Any]:
        """The controller parameters (registry names) and their values."""
        return {"K1": list(self.K1), "k2": self.k2, "K3": list(self.K3)}

    def overrides(self) -> tuple[str, ...]:
        """The gains as scenario ``--set`` items (``controller.K1=[...]`` ...)."""
        return tuple(f"controller.{k}={yaml_value(v)}" for k, v in self.values().items())

    def describe(self) -> str:
        """One line: ``K1 = [...], k2 = ..., K3 = [...]``."""
        return ", ".join(
            f"{k} = {[float(f'{x:.4g}') for x in v] if isinstance(v, list) else float(f'{v:.4g}')}"
            for k, v in self.values().items()
        )


@dataclass(frozen=True)
class Problem:
    """The campaign every candidate runs and how it is scored.

    ``scenario``: name or file; ``overrides``: ``--set`` items; ``vary``: ``--vary`` items;
    ``runs`` and ``seed``: the campaign's size and seed; ``miss_weight``: the weight of the p95
    miss distance (over the success radius) against the p95 path ratio in :func:`score`.
    """

    scenario: str
    runs: int
    overrides: tuple[str, ...] = ()
    vary: tuple[str, ...] = ()
    seed: int = 0
    miss_weight: float = 1.0

    def base(self) -> Scenario:
        """The base scenario (overrides applied), ConfigError if it does not load."""
        return load_scenario(self.scenario, list(self.overrides))


@dataclass(frozen=True)
class Evaluation:
    """One campaign scored: the objective and the figures it is made of."""

    objective: float
    feasible: bool
    success_rate: float
    path_p95: float
    """p95 of path length over straight distance of the arrived runs (NaN: none arrived)."""
    miss_p95_m: float
    """p95 of the miss distance [m]."""
    input_excess: float
    """Largest per-run peak |τ| over the vehicle's limit, minus 1 (0: within the limits)."""
    reason: str
    """Why a campaign is infeasible ("" when it is feasible)."""
    statistics: dict[str, Any] = field(repr=False, default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready (the campaign's statistics under ``statistics``)."""
        return {
            "objective": self.objective,
            "feasible": self.feasible,
            "success_rate": self.success_rate,
            "path_over_straight_p95": self.path_p95,
            "miss_distance_p95_m": self.miss_p95_m,
            "input_excess": self.input_excess,
            "reason": self.reason,
            "statistics": self.statistics,
        }


def score(result: CampaignResult, limits: np.ndarray, miss_weight: float) -> Evaluation:
    """The campaign's objective: smaller is better.

    Feasible (every run succeeds, no per-run peak |τ_u|, |τ_q|, |τ_r| beyond ``limits``):
    ``p95(path / straight) + miss_weight · p95(miss) / success_radius``. Otherwise
    ``INFEASIBLE + (1 − success rate) + input excess``.
    """
    stats = result.statistics()
    rate = float(stats["success_rate"])
    path = stats["path_over_straight"]["p95"]
    miss = stats["miss_distance_m"]["p95"]
    peaks = np.array([stats["peak_inputs"][k]["max"] or 0.0 for k in ("tau_u_N", "tau_q_Nm", "tau_r_Nm")])
    finite = np.isfinite(limits)
    excess = float(max(0.0, np.max(peaks[finite] / limits[finite]) - 1.0)) if finite.any() else 0.0
    reasons = []
    if rate < 1.0:
        reasons.append(f"{stats['runs'] - stats['succeeded']} of {stats['runs']} runs did not succeed")
    if excess > 0.0:
        reasons.append(f"a peak input {excess * 100:.0f} % beyond the vehicle's limits")
    path_p95 = float(path) if path is not None else math.nan
    miss_p95 = float(miss) if miss is not None else math.nan
    if reasons:
        objective = INFEASIBLE + (1.0 - rate) + excess
    else:
        objective = path_p95 + miss_weight * miss_p95 / float(stats["success_radius_m"])
    return Evaluation(objective, not reasons, rate, path_p95, miss_p95, excess, "; ".join(reasons), stats)


def evaluate(
    problem: Problem,
    gains: Gains,
    *,
    workers: int | None = 1,
    seed: int | None = None,
    runs: int | None = None,
    keep_trajectories: bool = False,
) -> tuple[Evaluation, CampaignResult]:
    """Run the problem's campaign with ``gains`` (and another ``seed`` or ``runs`` if given); score it."""
    spec = make_campaign(
        problem.scenario,
        runs or problem.runs,
        (*problem.overrides, *gains.overrides()),
        problem.vary,
        problem.seed if seed is None else seed,
    )
    result = run_campaign(spec, workers=workers, keep_trajectories=keep_trajectories)
    limits = np.asarray(problem.base().vehicle.limits, dtype=float)
    return score(result, limits, problem.miss_weight), result


def search_bounds(scn: Scenario, start: Gains, decades: float) -> list[tuple[float, float]]:
    """log10 bounds of :data:`DIMENSIONS`: ``decades`` around ``start``, within the registry's range.

    K3 and k2 stay below ``SAMPLED_FRACTION`` of the sampled-data bound with the scenario's AHRS and
    DVL periods (whole steps of ``sim.dt``).
    """
    if not decades > 0:
        raise ValueError(f"decades must be > 0, got {decades!r}")
    dt, sensors = scn.raw["sim"]["dt"], scn.raw["sensors"]
    period = {
        "K3": sensor_steps(1.0 / sensors["ahrs_rate"], dt) * dt,
        "k2": sensor_steps(1.0 / sensors["dvl_rate"], dt) * dt,
    }
    bounds = []
    for x, (name, _) in zip(start.log(), DIMENSIONS, strict=True):
        hi = setting(f"controller.{name}").hi
        top = math.inf if hi is None else float(hi)
        if name in period:
            top = min(top, SAMPLED_FRACTION * LIMIT / period[name])
        lo, up = x - decades, min(x + decades, math.log10(top))
        if not lo < up:
            raise ValueError(f"{name}: the start gain {10**x:g} is at or above the search's ceiling {top:g}")
        bounds.append((float(lo), float(up)))
    return bounds


def _pool(workers: int | None) -> ProcessPoolExecutor:
    """Worker processes (spawned, as the campaigns' own) that each run whole campaigns."""
    return ProcessPoolExecutor(
        max_workers=workers or usable_cores(), mp_context=multiprocessing.get_context("spawn")
    )


@dataclass(frozen=True)
class Task:
    """One campaign to score: ``gains`` on the problem's campaign, or on another ``seed`` / ``runs``."""

    gains: Gains
    seed: int | None = None
    runs: int | None = None
    keep_trajectories: bool = False


def _run_task(problem: Problem, task: Task) -> tuple[Evaluation, CampaignResult | None]:
    ev, result = evaluate(
        problem, task.gains, seed=task.seed, runs=task.runs, keep_trajectories=task.keep_trajectories
    )
    return ev, result if task.keep_trajectories else None


def evaluate_all(
    problem: Problem, tasks: Sequence[Task], workers: int | None = None
) -> list[tuple[Evaluation, CampaignResult | None]]:
    """Score every task, one campaign per worker process at a time.

    Each task's campaign result is returned only where the task keeps its trajectories (figures).
    """
    with _pool(workers) as pool:
        return list(pool.map(_run_task, [problem] * len(tasks), tasks))


class _Objective:
    """The search's objective, picklable for worker processes: log-gains → campaign objective."""

    def __init__(self, problem: Problem, k11: float) -> None:
        self.problem, self.k11 = problem, k11

    def __call__(self, x: np.ndarray) -> float:
        return evaluate(self.problem, Gains.from_log(x, self.k11))[0].objective


@dataclass(frozen=True)
class TuneResult:
    """What :func:`tune` found: the best gains, their objective and how the search went."""

    start: Gains
    best: Gains
    objective: float
    """The best candidate's objective on the tuning campaign."""
    evaluations: int
    generations: int
    history: tuple[float, ...]
    """The best objective after each generation."""
    bounds: tuple[tuple[float, float], ...]
    wall_s: float


@dataclass(frozen=True)
class TuneProgress:
    """One generation done: for progress reports."""

    generation: int
    generations: int
    best: float
    elapsed_s: float

    @property
    def eta_s(self) -> float:
        """Seconds left at the pace so far, if every generation runs (the search may stop earlier)."""
        return self.elapsed_s / self.generation * (self.generations - self.generation)


def tune(
    problem: Problem,
    *,
    decades: float = 3.0,
    generations: int = 10,
    popsize: int = 4,
    seed: int = 0,
    workers: int | None = None,
    progress: Callable[[TuneProgress], None] | None = None,
) -> TuneResult:
    """Search the law's gains for the smallest objective of ``problem``'s campaign.

    Differential evolution over :func:`search_bounds` (``popsize`` × 5 candidates per generation,
    ``generations`` generations, seeded by ``seed``; the start gains are one of the first
    candidates). ``workers`` processes (None: the usable cores) each run whole campaigns.
    """
    if generations < 1 or popsize < 1:
        raise ValueError(f"generations and popsize must be >= 1, got {generations} and {popsize}")
    scn = problem.base()
    start = Gains.of(scn.gains)
    bounds = search_bounds(scn, start, decades)
    x0 = np.clip(start.log(), [b[0] for b in bounds], [b[1] for b in bounds])
    history: list[float] = []
    t0 = time.perf_counter()

    def generation_done(intermediate_result: Any) -> None:
        history.append(float(intermediate_result.fun))
        if progress is not None:
            progress(TuneProgress(len(history), generations, history[-1], time.perf_counter() - t0))

    objective = _Objective(problem, start.K1[0])
    with _pool(workers) as pool:
        found = differential_evolution(
            objective,
            bounds,
            x0=x0,
            seed=seed,
            maxiter=generations,
            popsize=popsize,
            polish=False,
            tol=0.0,  # every generation runs: the INFEASIBLE offset would look converged to rtol
            updating="deferred",
            workers=pool.map,
            callback=generation_done,
        )
    return TuneResult(
        start=start,
        best=Gains.from_log(found.x, start.K1[0]),
        objective=float(found.fun),
        evaluations=int(found.nfev),
        generations=len(history),
        history=tuple(history),
        bounds=tuple(bounds),
        wall_s=time.perf_counter() - t0,
    )
