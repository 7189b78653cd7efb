"""The figure of a gain tuning: the search's progress and the candidates on the fresh campaign."""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path

import numpy as np
from matplotlib.ticker import MaxNLocator

from auv_homing_ros.campaign.tuning import INFEASIBLE, Evaluation, TuneResult
from auv_homing_ros.plots.base import new_figure, output_dir, save

__all__ = ["plot_tuning"]


def plot_tuning(
    found: TuneResult, fresh: Mapping[str, Evaluation], out_dir: str | os.PathLike[str]
) -> list[Path]:
    """Write ``tuning.png`` into ``out_dir``; return its path.

    Left: the best objective after each generation (feasible generations only; an infeasible best
    is marked at the bottom). Middle and right: each candidate's p95 path over straight distance
    and p95 miss distance [m] on the fresh campaign, hatched where the campaign was infeasible.
    """
    out = output_dir(out_dir)
    fig = new_figure((12.0, 4.0))
    ax_h, ax_p, ax_m = fig.subplots(1, 3)
    gen = np.arange(1, len(found.history) + 1)
    best = np.array(found.history)
    ok = best < INFEASIBLE
    ax_h.plot(gen[ok], best[ok], "o-", color="C0", label="best feasible")
    if np.any(~ok):
        floor = float(np.min(best[ok])) if np.any(ok) else 0.0
        ax_h.plot(
            gen[~ok], np.full(int(np.sum(~ok)), floor), "x", color="C3", label="no feasible candidate yet"
        )
    ax_h.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax_h.set_xlabel("generation")
    ax_h.set_ylabel("objective (tuning campaign)")
    ax_h.set_title(f"search: {found.evaluations} campaigns, {found.wall_s:.0f} s")
    ax_h.legend(loc="upper right", fontsize="small")
    names = list(fresh)
    x = np.arange(len(names))
    for ax, values, label in (
        (ax_p, [fresh[n].path_p95 for n in names], "p95 path / straight distance"),
        (ax_m, [fresh[n].miss_p95_m for n in names], "p95 miss distance [m]"),
    ):
        bars = ax.bar(x, np.nan_to_num(values, nan=0.0), color=[f"C{i}" for i in range(len(names))])
        for bar, n, v in zip(bars, names, values, strict=True):
            if not fresh[n].feasible:
                bar.set_hatch("//")
                bar.set_alpha(0.5)
            if not np.isfinite(v):
                centre = bar.get_x() + bar.get_width() / 2
                ax.annotate("none arrived", (centre, 0.0), ha="center", va="bottom")
        ax.set_xticks(x, names, rotation=15, ha="right", fontsize="small")
        ax.set_ylabel(label)
        ax.set_title("fresh campaign (hatched: infeasible)")
    return [save(fig, out / "tuning.png")]
