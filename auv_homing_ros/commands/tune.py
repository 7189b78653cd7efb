"""``auv-homing tune``: search the law's gains for the best campaign objective; write an overlay.

``auv-homing tune SCENARIO --runs N [--set ...] [--vary KEY=DIST ...] [--generations G]
[--popsize P] [--decades D] [--miss-weight W] [--seed S] [--compare FILE ...] [--validate-runs N]
[--validate-seed S] [--workers K] [--out DIR] [--json]``

Every candidate runs the same campaign (``--seed``); the objective is the p95 path over the
straight distance plus ``--miss-weight`` × the p95 miss distance over the success radius, for a
campaign where every run succeeds and no peak input exceeds the vehicle's limits (any other
campaign scores 1000 and more). The search is differential evolution over log10 of k12, k13, k2,
k31 and k32 (``--decades`` around the scenario's gains, below half the sampled-data bound).
Then the scenario's gains, each ``--compare`` overlay and the tuned gains run a fresh campaign with
another seed (``--validate-seed``). Written into ``--out``: ``controller_tuned.yaml`` (a controller
parameter overlay of K1, k2, K3 and the ``saturate`` the campaigns ran with: load it after
``config/controller.yaml``), ``tune.json`` (the report), ``tuning.png``
(the search and the candidates) and the tuned gains' campaign figures.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
from pathlib import Path
from typing import Any

from auv_homing_ros.campaign import VARY_GRAMMAR, Gains, Problem, Task, TuneProgress, evaluate_all, tune
from auv_homing_ros.campaign.tuning import Evaluation
from auv_homing_ros.commands.common import add_scenario_arguments, json_safe
from auv_homing_ros.errors import ConfigError
from auv_homing_ros.plots import plot_campaign, plot_tuning
from auv_homing_ros.settings.param_files import node_values, overlay_file, read_parameter_file
from auv_homing_ros.settings.registry import node_setting

_EPILOG = (
    VARY_GRAMMAR
    + """

Example (the gains for random headings and currents of up to 1 m/s, against the shipped overlay):
  auv-homing tune paper_section6 --runs 64 --generations 10 \\
      --vary 'scenario.start_rpy_deg[2]=angle()' --vary 'scenario.current=ball(1.0)' \\
      --compare config/controller_robust.yaml --out out/tune"""
)


def _law_overlay(path: str, start: Gains) -> Gains:
    """The law gains of a controller overlay (``start``'s for the gains it leaves out)."""
    values = node_values("controller", read_parameter_file(path, "controller"), path)
    law = {k: v for k, v in values.items() if (s := node_setting("controller", k)) and s.group == "law"}
    unknown = sorted(set(law) - {"K1", "k2", "K3"})
    if unknown:
        raise ConfigError(
            f"{path}: tune compares K1, k2 and K3 only; the file also sets {', '.join(unknown)}"
        )
    return Gains.of({**start.values(), **law})


def _write_atomically(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file in the same folder (never half-written)."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    try:
        with os.fdopen(fd, "w") as f:
            f.write(text)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _as_dict(e: Evaluation | None) -> dict[str, Any] | None:
    return None if e is None else e.to_dict()


def _row(name: str, tuning: Evaluation | None, fresh: Evaluation) -> str:
    t = f"{tuning.objective:10.4f}" if tuning is not None else f"{'-':>10}"
    return (
        f"  {name:28} {t} {fresh.objective:10.4f} {fresh.success_rate * 100:8.1f} % "
        f"{fresh.path_p95:9.4f} {fresh.miss_p95_m:10.4f}  {fresh.reason}"
    )


def run(args: argparse.Namespace) -> int:
    """Tune, validate on a fresh campaign, write the overlay, report and figures; exit 0."""
    for name in ("runs", "generations", "popsize", "validate_runs"):
        value = getattr(args, name)
        if value is not None and value < 1:
            raise ConfigError(f"--{name.replace('_', '-')}: expected a positive number, got {value}")
    if not args.decades > 0:
        raise ConfigError(f"--decades: expected a positive number, got {args.decades}")
    if not args.miss_weight >= 0:
        raise ConfigError(f"--miss-weight: expected a number >= 0, got {args.miss_weight}")
    problem = Problem(
        args.scenario, args.runs, tuple(args.overrides), tuple(args.vary), args.seed, args.miss_weight
    )
    base = problem.base()
    start = Gains.of(base.gains)
    compared = {Path(f).name: _law_overlay(f, start) for f in args.compare}
    out = Path(args.out)

    def report_progress(p: TuneProgress) -> None:
        print(
            f"tune: generation {p.generation}/{p.generations}  best objective {p.best:.4f}  "
            f"{p.elapsed_s:.0f} s, at most {p.eta_s:.0f} s left",
            file=sys.stderr,
        )

    found = tune(
        problem,
        decades=args.decades,
        generations=args.generations,
        popsize=args.popsize,
        seed=args.seed,
        workers=args.workers,
        progress=report_progress,
    )
    fresh_seed = args.seed + 1 if args.validate_seed is None else args.validate_seed
    fresh_runs = args.validate_runs or args.runs
    print(f"tune: validating on a fresh campaign ({fresh_runs} runs, seed {fresh_seed})", file=sys.stderr)
    candidates = {"scenario's gains": start, **compared, "tuned": found.best}
    names = list(candidates)
    tasks = [Task(g) for g in list(candidates.values())[:-1]]  # the tuned gains' figure is the search's
    tasks += [Task(g, fresh_seed, fresh_runs, keep_trajectories=n == "tuned") for n, g in candidates.items()]
    scored = evaluate_all(problem, tasks, args.workers)
    k = len(names) - 1
    tuning: dict[str, Evaluation | None] = {n: ev for n, (ev, _) in zip(names[:k], scored[:k], strict=True)}
    tuning["tuned"] = None
    fresh = {n: ev for n, (ev, _) in zip(names, scored[k:], strict=True)}
    tuned_campaign = scored[-1][1]  # the last task, the only one that keeps its trajectories
    if tuned_campaign is None:
        raise RuntimeError("the tuned gains' campaign kept no trajectories")
    out.mkdir(parents=True, exist_ok=True)

    header = (
        f"auv-homing tune {args.scenario}: {found.evaluations} campaigns of {args.runs} runs in "
        f"{found.wall_s:.0f} s ({found.generations} generations); tuned {found.best.describe()}"
    )
    # The campaigns ran with the scenario's actuator clipping: the gains are tuned for it.
    tuned_values = {**found.best.values(), "saturate": bool(base.gains.saturate)}
    overlay = overlay_file(
        "controller",
        tuned_values,
        f"{header}\nLoad after config/controller.yaml (later files win); tune.json has the report.",
    )
    _write_atomically(out / "controller_tuned.yaml", overlay)
    figures = [str(p) for p in (*plot_tuning(found, fresh, out), *plot_campaign(tuned_campaign, out))]
    report = {
        "scenario": args.scenario,
        "overrides": list(args.overrides),
        "vary": list(args.vary),
        "runs": args.runs,
        "seed": args.seed,
        "miss_weight": args.miss_weight,
        "search": {
            "method": "scipy.optimize.differential_evolution over log10(k12, k13, k2, k31, k32)",
            "bounds_log10": [list(b) for b in found.bounds],
            "generations": found.generations,
            "evaluations": found.evaluations,
            "history": list(found.history),
            "wall_s": found.wall_s,
        },
        "validation": {"runs": fresh_runs, "seed": fresh_seed},
        "candidates": {
            name: {
                "gains": gains.values(),
                "tuning_campaign": (
                    {"objective": found.objective} if name == "tuned" else _as_dict(tuning[name])
                ),
                "fresh_campaign": fresh[name].to_dict(),
            }
            for name, gains in candidates.items()
        },
        "overlay": str(out / "controller_tuned.yaml"),
        "figures": figures,
    }
    _write_atomically(out / "tune.json", json.dumps(json_safe(report), indent=1) + "\n")
    if args.json:
        print(json.dumps(json_safe(report)))
        return 0
    print(header)
    print(
        f"  {'gains':28} {'objective':>10} {'objective':>10} {'success':>10} {'p95 path':>9} {'p95 miss':>10}"
    )
    print(f"  {'':28} {'(tuning)':>10} {'(fresh)':>10} {'(fresh)':>10} {'(fresh)':>9} {'[m]':>10}")
    for name in candidates:
        print(_row(name, tuning[name], fresh[name]))
    print(f"wrote {out / 'controller_tuned.yaml'}, {out / 'tune.json'}, " + ", ".join(figures))
    return 0


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Add the ``tune`` sub-command."""
    p = sub.add_parser(
        "tune",
        help="search the law's gains for the best campaign objective and write a parameter overlay",
        description=__doc__,
        epilog=_EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    add_scenario_arguments(p)
    p.add_argument("--runs", type=int, default=64, metavar="N", help="runs of each candidate's campaign (64)")
    p.add_argument("--vary", action="append", default=[], metavar="KEY=DIST", help="vary a key (below)")
    p.add_argument("--generations", type=int, default=10, metavar="G", help="at most G generations (10)")
    p.add_argument("--popsize", type=int, default=4, metavar="P", help="P x 5 candidates per generation (4)")
    p.add_argument(
        "--decades", type=float, default=3.0, metavar="D", help="search D decades around the gains (3)"
    )
    p.add_argument(
        "--miss-weight", type=float, default=1.0, metavar="W", help="weight of the p95 miss distance (1)"
    )
    p.add_argument("--seed", type=int, default=0, help="seed of the search and of its campaign (0)")
    p.add_argument(
        "--compare", action="append", default=[], metavar="FILE", help="a controller overlay to compare"
    )
    p.add_argument("--validate-runs", type=int, metavar="N", help="runs of the fresh campaign (--runs)")
    p.add_argument("--validate-seed", type=int, metavar="S", help="seed of the fresh campaign (--seed + 1)")
    p.add_argument("--workers", type=int, metavar="K", help="worker processes (default: one per usable core)")
    p.add_argument("--out", default="out/tune", metavar="DIR", help="where to write (out/tune)")
    p.add_argument("--json", action="store_true", help="print the report as one JSON object")
    p.set_defaults(func=run)
