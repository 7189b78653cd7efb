"""The campaign figures: wall time and peak memory of a paper-scenario campaign on local workers."""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import time
from typing import Any

from auv_homing_ros.settings.scenario import load_scenario
from auv_homing_ros.simulation.closed_loop import LOG_FIELDS
from auv_homing_ros.simulation.run import settings_of

__all__ = ["CAMPAIGN_VARY", "campaign_figures"]

#: What varies between the runs of the benchmark campaign: issue 16's headings (±30°), currents
#: (0.5 m/s from any horizontal direction) and timing noise.
CAMPAIGN_VARY = (
    "usbl.toa_noise_std=loguniform(2.6e-7,5e-6)",
    "scenario.start_rpy_deg[2]=uniform(-30,30)",
    "scenario.current=circle(0.5)",
)


def campaign_figures(runs: int, workers: int, extrapolate_to: int) -> dict[str, Any]:
    """Run a ``runs``-run campaign with ``workers`` processes; figures scaled to ``extrapolate_to`` runs.

    When ``runs < extrapolate_to`` (``--quick``) the wall time for ``extrapolate_to`` runs is the
    measured one times ``extrapolate_to / runs`` and says so; memory is as measured.
    """
    cmd = [sys.executable, "-m", "auv_homing_ros.cli", "montecarlo", "paper_section6", "--runs", str(runs)]
    cmd += ["--workers", str(workers), "--json"]
    for v in CAMPAIGN_VARY:
        cmd += ["--vary", v]
    with tempfile.TemporaryDirectory() as plots:  # --plot: the trajectories are kept, as a user would
        t0 = time.perf_counter()
        proc = subprocess.run(
            [*cmd, "--plot", plots], capture_output=True, text=True, timeout=7200, check=False
        )
        wall_process = time.perf_counter() - t0
    if proc.returncode != 0:
        return {"error": f"campaign failed (exit {proc.returncode}): {proc.stderr.strip()[-400:]}"}
    rep = json.loads(proc.stdout.strip().splitlines()[-1])
    timing, memory = rep["timing"], rep["memory"]
    scale = extrapolate_to / runs
    worker_mib = memory["worker_peak_rss_mib"] or 0.0
    main_mib = max(memory["main_peak_rss_mib"], memory.get("main_peak_rss_with_plots_mib") or 0.0)
    total_mib = main_mib + workers * worker_mib
    scn = load_scenario("paper_section6")
    cfg = settings_of(scn)
    n_log = cfg.n_steps // cfg.log_every + 2  # rows run_closed_loop allocates: LOG_FIELDS + z1 (M)
    full_log_mib = extrapolate_to * n_log * (len(LOG_FIELDS) + scn.array.n_pairs) * 8 / 2**20
    return {
        "command": "auv-homing " + " ".join(cmd[3:]) + " --plot TMPDIR",
        "runs": runs,
        "workers": workers,
        "extrapolated_to": extrapolate_to,
        "extrapolated": runs != extrapolate_to,
        "wall_s": timing["wall_s"],
        "process_wall_s": wall_process,
        "wall_s_for_target_runs": timing["wall_s"] * scale,
        "process_wall_s_for_target_runs": wall_process * scale,
        "runs_per_s": timing["runs_per_s"],
        "batch_size": timing["batch_size"],
        "batches": timing["batches"],
        "batch_runs_per_s": timing["batch_runs_per_s"],
        "cpu_s": timing["batches_cpu_s"],
        "cpu_s_per_run": timing["batches_cpu_s"] / runs,
        "free_cores_estimate_s_for_target_runs": timing["batches_cpu_s"] / workers * scale,
        "simulated_s": timing["simulated_s"],
        "aggregate_rtf": timing["simulated_s"] / timing["wall_s"],
        "memory": memory,
        "total_peak_rss_mib": total_mib,
        "full_log_alternative_mib": full_log_mib,
        "statistics": rep["statistics"],
        "vary": list(CAMPAIGN_VARY),
    }
