"""``BENCHMARKS.md`` from the suite's results: machine, targets met / not met, every figure."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from suite.external import measured_at

__all__ = ["render_markdown"]


def _g(x: float | None, digits: int = 3) -> str:
    if x is None:
        return "—"
    if abs(x) >= 1000:
        return f"{x:,.0f}"
    return f"{x:.{digits}g}"


def _med(s: dict[str, Any], digits: int = 3) -> str:
    return _g(s["median"], digits)


def _spread(s: dict[str, Any], digits: int = 3) -> str:
    return f"{_g(s['min'], digits)} – {_g(s['max'], digits)} (n={s['n']})"


def _three(s: dict[str, Any], digits: int) -> str:
    return " / ".join(_g(s[k], digits) for k in ("median", "p95", "max"))


def _table(header: list[str], rows: list[list[str]]) -> list[str]:
    """A Markdown table; a ``|`` inside a cell is escaped so that it stays in its column."""

    def cells(values: list[str]) -> str:
        return "| " + " | ".join(v.replace("|", "\\|") for v in values) + " |"

    out = [cells(header), "|" + "|".join("---" for _ in header) + "|"]
    out += [cells(r) for r in rows]
    return [*out, ""]


def _figure_value(value: Any) -> str:
    """A script's figure for the table: floats to 4 significant digits, anything else as given."""
    return f"{value:.4g}" if isinstance(value, float) else str(value)


def render_markdown(res: dict[str, Any]) -> str:
    """The whole ``BENCHMARKS.md`` text for the results of :func:`~.suite.run_suite`."""
    m = res["machine"]
    quick = res["mode"] == "quick"
    written_by = (
        "`python benchmarks/run_suite.py --quick`" if quick else "`make bench` (`benchmarks/run_suite.py`)"
    )
    lines = [
        "# Benchmarks",
        "",
        f"Written by {written_by} on {res['date_utc']}; the suite took {res['suite_wall_s']:.0f} s. "
        "Every number below comes from that run unless marked as carried from an earlier one. "
        "Timings are medians of repeated runs with their "
        "spread (min – max, n samples); each baseline was measured in the same run. The machine may be "
        "shared: compare figures within one file, not across files. `docs/benchmarks.md` says what "
        "each figure measures.",
        "",
    ]
    if quick:
        lines += [
            "**Quick mode**: fewer repeats, short horizons, and the campaign figure extrapolated from a "
            "smaller campaign (labelled). The ROS scripts are not run. Run `make bench` for the full suite.",
            "",
        ]
    lines += _selection(res)
    lines += ["## Machine", ""]
    mem = m["memory_gib"]
    lines += _table(
        ["", ""],
        [
            ["CPU", m["cpu_model"]],
            ["cores (logical / usable)", f"{m['logical_cores']} / {m['usable_cores']}"],
            ["memory", f"{mem:.1f} GiB" if mem else "unknown"],
            ["load average at start (1, 5, 15 min)", ", ".join(f"{x:.2f}" for x in m["load_average_1_5_15"])],
            ["OS", m["os"]],
            [
                "Python / numpy / scipy / numba / dask",
                f"{m['python']} / {m['numpy']} / {m['scipy']} / {m['numba']} / {m['dask']}",
            ],
            ["numba threads", str(m["numba_threads"])],
            ["git commit", m["git_commit"]],
        ],
    )
    lines += ["## Targets", ""]
    lines += _table(
        ["figure", "target", "measured (median)", "verdict"],
        [[t["figure"], t["target"], t["measured"], f"**{t['verdict']}**"] for t in res["targets"]],
    )
    lines += _single_run(res) + _law(res) + _batch(res) + _campaign(res) + _quality(res) + _external(res)
    return "\n".join(lines).rstrip() + "\n"


def _selection(res: dict[str, Any]) -> list[str]:
    """The notes on scripts selected by ``--scripts`` and carried by ``--carry-from`` (may be none)."""
    lines: list[str] = []
    selected = res.get("scripts_selected")
    carried = res.get("scripts_carried") or []
    if selected is not None:
        lines += [
            "**Selected scripts** (`run_suite.py --scripts`): the suite's own figures and "
            + ", ".join(f"`{Path(s).name}`" for s in selected)
            + "; the other scripts were not run in this run (marked below). Run `make bench` for "
            "every script.",
            "",
        ]
    if carried:
        lines += [
            "**Carried from earlier runs** (`run_suite.py --carry-from`): "
            + ", ".join(f"`{Path(s).name}` (measured at {measured_at(res['external'][s])})" for s in carried)
            + ". Their figures are that run's, not this one's; each is marked where it appears.",
            "",
        ]
    return lines


def _single_run(res: dict[str, Any]) -> list[str]:
    s, b = res["single_run"], res["python_baseline"]
    lines = [
        "## Single run: real-time factor",
        "",
        f"The paper scenario (`paper_section6`: Section V law, sensors and law at 100 Hz, RK4 at 10 ms) "
        f"until the overflight at t = {s['sim_seconds']:.2f} s, through `simulate()` (the compiled "
        "`run_closed_loop`, full log included). RTF = simulated seconds / wall seconds.",
        "",
    ]
    rows = [
        ["compiled (numba): wall time of the full run", _med(s["wall_s"]) + " s", _spread(s["wall_s"])],
        ["compiled (numba): RTF", _med(s["rtf"]) + "x", _spread(s["rtf"])],
        [
            "compiled (numba): RTF per CPU second of the process",
            _med(s["rtf_cpu"]) + "x",
            _spread(s["rtf_cpu"]),
        ],
    ]
    if "error" in b:
        rows.append(["baseline: plain Python + numpy", b["error"], ""])
    else:
        speedup = s["rtf"]["median"] / b["rtf"]["median"]
        rows += [
            [
                f"baseline: the same code, `NUMBA_DISABLE_JIT=1`, {b['sim_seconds']:g} s of sim time: RTF",
                _med(b["rtf"]) + "x",
                _spread(b["rtf"]),
            ],
            [
                "baseline: full run, **extrapolated** from those seconds",
                f"{b['full_run_wall_s_extrapolated']:.0f} s",
                "",
            ],
            ["speed-up of the compiled loop over the baseline", f"{speedup:,.0f}x", ""],
        ]
    return lines + _table(["", "median", "spread"], rows)


def _law(res: dict[str, Any]) -> list[str]:
    law, b, br = res["law"], res["python_baseline"], res["step_breakdown"]
    lines = [
        "## Control law: µs per evaluation",
        "",
        f"Eqs. (11) and (13) with the {law['receivers']}-receiver array ({law['pairs']} TDOA pairs), one "
        "representative measurement set. `compute` from Python is what a ROS node pays per message "
        "(argument conversion and the compiled call); the compiled loop is what the simulator pays.",
        "",
    ]
    rows = [
        [
            "`HomingController.compute` from Python",
            _med(law["python_compute_us"]),
            _spread(law["python_compute_us"]),
        ],
        ["`homing_law` in a compiled loop", _med(law["compiled_loop_us"]), _spread(law["compiled_loop_us"])],
    ]
    if "law_us" in b:
        rows.append(
            [
                "baseline: `compute` with `NUMBA_DISABLE_JIT=1` (plain Python)",
                _med(b["law_us"]),
                _spread(b["law_us"]),
            ]
        )
    lines += _table(["", "µs (median)", "spread"], rows)
    single = res["single_run"]
    step_us = single["wall_s"]["median"] / (single["sim_seconds"] / 0.01) * 1e6
    parts = sum(br[k]["median"] for k in ("rk4_step_us", "measure_tdoa_us", "homing_law_us"))
    lines += [
        "Where a paper-scenario step goes (all three run at every 10 ms step there), compiled loops:",
        "",
    ]
    lines += _table(
        ["piece", "µs per call (median)", "spread"],
        [
            ["`rk4_step` (eq. 10, four evaluations)", _med(br["rk4_step_us"]), _spread(br["rk4_step_us"])],
            [
                "`measure_tdoa` (17 spherical arrivals, 136 pairs)",
                _med(br["measure_tdoa_us"]),
                _spread(br["measure_tdoa_us"]),
            ],
            ["`homing_law`", _med(br["homing_law_us"]), _spread(br["homing_law_us"])],
            ["sum", _g(parts), ""],
            ["whole step in the single run (wall / steps)", _g(step_us), ""],
        ],
    )
    return lines


def _batch(res: dict[str, Any]) -> list[str]:
    bs = res["batch_scaling"]
    lines = [
        "## Batched simulation: runs per second against batch size",
        "",
        f"`simulate_batch` on the paper scenario cut to {bs['horizon_s']:g} s of simulated time "
        f"({bs['steps_per_run']} steps per run, so that batch 1000 stays affordable); serial kernel, "
        f"and the same kernel over {bs['threads']} numba threads (`parallel=True`). Baseline: a Python "
        "loop of single `run_closed_loop` calls over the same horizon. Each run is a full closed loop: "
        "the batch amortises the call and log overheads, and it is the threads that make the cost per "
        "run fall, up to the number of free cores.",
        "",
    ]
    rows = []
    for r in bs["rows"]:
        rows.append(
            [
                r["kind"],
                str(r["batch"]),
                _med(r["runs_per_s"]),
                _spread(r["runs_per_s"]),
                _med(r["cost_per_run_ms"]),
                _med(r["us_per_run_step"]),
                _med(r["sim_seconds_per_wall_second"]),
            ]
        )
    return lines + _table(
        ["kind", "batch", "runs/s", "runs/s spread", "ms per run", "µs per run-step", "sim s / wall s"], rows
    )


def _campaign(res: dict[str, Any]) -> list[str]:
    c = res["campaign"]
    lines = ["## 1000-run paper-scenario campaign", ""]
    if "error" in c:
        return [*lines, f"Not measured: {c['error']}", ""]
    st = c["statistics"]
    single = res["single_run"]["wall_s"]["median"]
    how = (
        f"**extrapolated** ×{c['extrapolated_to'] / c['runs']:g} from {c['runs']} runs"
        if c["extrapolated"]
        else ("measured")
    )
    mem = c["memory"]
    lines += [
        f"`{c['command']}` ({c['workers']} worker processes, batches of {c['batch_size']}; varied: "
        + ", ".join(f"`{v}`" for v in c["vary"])
        + "). Run once (it is the longest figure); the spread is that of its batches' throughput.",
        "",
    ]
    lines += _table(
        ["", "value"],
        [
            [
                f"campaign wall time for {c['extrapolated_to']} runs ({how})",
                f"{c['wall_s_for_target_runs']:.1f} s",
            ],
            ["measured campaign wall time", f"{c['wall_s']:.1f} s for {c['runs']} runs"],
            ["measured process wall time (start-up, campaign, plots)", f"{c['process_wall_s']:.1f} s"],
            ["runs/s (whole campaign)", f"{c['runs_per_s']:.2f}"],
            [
                "simulated time, all runs / campaign RTF (sim s per wall s)",
                f"{c['simulated_s']:,.0f} s / {c['aggregate_rtf']:,.0f}x",
            ],
            [
                "CPU time of the batches (all workers) / per run",
                f"{c['cpu_s']:.0f} s / {c['cpu_s_per_run']:.3f} s",
            ],
            [
                f"**estimate** with {c['workers']} free cores, {c['extrapolated_to']} runs (CPU s / workers)",
                f"{c['free_cores_estimate_s_for_target_runs']:.0f} s",
            ],
            [
                "runs/s per batch, in its worker: median (min – max)",
                f"{_g(c['batch_runs_per_s']['median'])} ({_g(c['batch_runs_per_s']['min'])} – "
                f"{_g(c['batch_runs_per_s']['max'])}), {c['batches']} batches",
            ],
            [
                "baseline: as many single runs one after the other (measured single-run time × runs)",
                f"{single * c['extrapolated_to']:.0f} s",
            ],
            [
                "peak RSS, main process (campaign / with the plots)",
                f"{mem['main_peak_rss_mib']:.0f} / {_g(mem.get('main_peak_rss_with_plots_mib'))} MiB",
            ],
            ["peak RSS, largest worker", f"{_g(mem['worker_peak_rss_mib'])} MiB"],
            ["peak RSS, total (main + workers × largest)", f"{c['total_peak_rss_mib']:.0f} MiB"],
            ["kept results (summaries + decimated trajectories)", f"{mem['results_mib']:.1f} MiB"],
            [
                "baseline: full logs of every run kept (computed, not run)",
                f"{c['full_log_alternative_mib']:,.0f} MiB",
            ],
            [
                f"success rate (miss distance within {st['success_radius_m']:g} m) / arrival rate in time",
                f"{st['success_rate'] * 100:.1f} % / {st['arrival_rate'] * 100:.1f} %",
            ],
            [
                "miss distance (closest approach, runs go on to the overflight) median / p95 / p99 / max",
                "{} / {} / {} / {} m".format(
                    *(_g(st["miss_distance_m"][k]) for k in ("median", "p95", "p99", "max"))
                ),
            ],
            [
                "time to arrive median / p95 / max",
                "{} / {} / {} s".format(
                    *(_g(st["time_to_arrive_s"][k], 4) for k in ("median", "p95", "max"))
                ),
            ],
            [
                "path over straight distance median / p95 / max",
                "{} / {} / {}".format(
                    *(_g(st["path_over_straight"][k], 4) for k in ("median", "p95", "max"))
                ),
            ],
        ],
    )
    return lines


def _quality(res: dict[str, Any]) -> list[str]:
    q = res["quality"]
    lines = [
        "## Homing quality (paper scenario)",
        "",
        f"Kinematic limit: the straight {q['straight_distance_m']:.1f} m at |v_r| = V_d with the best "
        f"crab angle against the current takes **{q['kinematic_limit_s']:.1f} s** "
        "(`benchmarks/suite/quality.py` derives it). "
        "Both laws in the same current, noise-free and deterministic (one run each).",
        "",
    ]
    rows = []
    for key, name in (
        ("section_v", "Section V (eqs. 11, 13)"),
        ("section_iv_baseline", "Section IV baseline"),
    ):
        r = q[key]
        rows.append(
            [
                name,
                "yes" if r["arrived"] else "no",
                _g(r["t_arrival_s"], 5) + " s" if r["t_arrival_s"] is not None else "—",
                _g(r["arrival_over_limit"], 4),
                f"{r['path_length_m']:.1f} m",
                f"{r['path_over_straight']:.4f}",
            ]
        )
    return lines + _table(
        ["law", "arrived", "arrival time", "arrival / limit", "path", "path / straight"], rows
    )


def _external(res: dict[str, Any]) -> list[str]:
    lines = ["## Scripts in benchmarks/ (ROS, recorder, between pings, robustness, buoyancy, sampling)", ""]
    for script, e in res["external"].items():
        origin = measured_at(e)
        status = f"{e['status']}, at {origin} (carried from that run)" if origin else e["status"]
        lines += [f"### `{script}`", "", f"Measures: {e['measures']}. Status: **{status}**.", ""]
        if e.get("figures"):
            rows = []
            for f in e["figures"]:
                base = f.get("baseline")
                base_txt = (
                    ", ".join(f"{k} {_figure_value(v)}" for k, v in base.items())
                    if isinstance(base, dict)
                    else str(base or "—")
                )
                verdict = "—" if "met" not in f else ("**met**" if f["met"] else "**not met**")
                rows.append(
                    [
                        str(f.get("name", "")),
                        _figure_value(f.get("median", f.get("value", "—"))),
                        _figure_value(f.get("p99", "—")),
                        f"{_figure_value(f.get('min', '—'))} – {_figure_value(f.get('max', '—'))}"
                        if "min" in f
                        else "—",
                        str(f.get("unit", "")),
                        base_txt,
                        str(f.get("target", "—")),
                        verdict,
                        str(f.get("note", "")),
                    ]
                )
            lines += _table(
                [
                    "figure",
                    "median",
                    "p99",
                    "spread",
                    "unit",
                    "baseline (same run)",
                    "target",
                    "verdict",
                    "note",
                ],
                rows,
            )
        if e.get("stdout"):
            lines += ["The script's output:", "", "```", e["stdout"].rstrip(), "```", ""]
        if e.get("stderr_tail"):
            lines += ["stderr (end):", "", "```", e["stderr_tail"], "```", ""]
    return lines
