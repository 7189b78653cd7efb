"""The figures measured by the scripts in ``benchmarks/``, each run as a subprocess."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

__all__ = [
    "EXTERNAL_SCRIPTS",
    "EXTERNAL_TIMEOUTS_S",
    "carry_forward",
    "parse_bench_output",
    "print_figures",
    "run_external",
    "select_scripts",
]

#: Script (relative to the repository root) → what it measures.
EXTERNAL_SCRIPTS = {
    "benchmarks/bench_ros.py": "through ROS: controller latency (median, p99) vs bare rclpy round trip; "
    "SIL real-time factor with and without recording",
    "benchmarks/bench_recorder.py": "recorder: messages per second without loss",
    "benchmarks/bench_sil_recording.py": "SIL real-time factor with and without recording; "
    "recorder CPU during SIL",
    "benchmarks/bench_log_info.py": "auv-homing info on the demo log: from the summary and indexes, "
    "against reading every message",
    "benchmarks/bench_between_pings.py": "between pings: zero-order hold against rotation "
    "by the attitude change, 1 s and 2 s pings, against a ping every step",
    "benchmarks/bench_robustness.py": "robustness campaign: 200 supervised runs with "
    "bad sensors and the settings of config/controller_robust.yaml; success rate >= 99 %",
    "benchmarks/bench_buoyancy.py": "net buoyancy 0 to 1 % of W (and heavy) in the paper scenario: miss "
    "distance and arrival, the paper's law against the heave_compensation option (beyond the paper)",
    "benchmarks/bench_sampling.py": "AHRS rate 100 to 5 Hz in the paper scenario against the sampled-data "
    "bound K3 T < 2: where it stops homing and arriving",
    "benchmarks/bench_hostile.py": "hostile inputs against live usbl_driver and controller (UDP and topic "
    "fuzz, hostile set_parameters, mismatching geometry, future and backward stamps, a 2 kHz TDOA flood "
    "from another process): node exits, non-finite commands, AHRS answered, homing resumed; the driver's "
    "sustained ping rate",
    "benchmarks/bench_inputs.py": "direction inputs: latency compensation on against off (commercial USBL, "
    "1 deg, 1 Hz, 0.3 s); 200-start Monte Carlo of the TDOA source against the direction source",
    "benchmarks/bench_tune.py": "auv-homing tune on the paper scenario from any heading in currents up to "
    "1 m/s: the tuned gains against the paper's and config/controller_robust.yaml on a fresh campaign; "
    "the search's wall time",
    "benchmarks/bench_signals.py": "stop requests: 200 start, run 0.1-3 s, SIGINT cycles and 200 with "
    "SIGTERM for each of the five nodes: gone within 10 s with status 0 (or the signal's before start-up), "
    "no traceback or crash; the default executor against EventsExecutor",
}
#: Scripts that need more than run_external's default time (400 supervised runs and two SIL runs;
#: 3,600 node starts).
EXTERNAL_TIMEOUTS_S = {"benchmarks/bench_inputs.py": 7200.0, "benchmarks/bench_signals.py": 7200.0}


def print_figures(figures: list[dict[str, Any]]) -> None:
    """A script's last output: each figure with a target as met or NOT met, then the
    ``BENCH_JSON {...}`` line :func:`parse_bench_output` reads."""
    for f in figures:
        if "met" in f:
            value = f"{f['median']:.4g}" if isinstance(f.get("median"), float) else str(f.get("median"))
            note = f"; {f['note']}" if f.get("note") else ""
            verdict = "met" if f["met"] else "NOT met"
            print(f"{verdict:>8}  {f['name']}: {value} {f.get('unit', '')} (target {f.get('target')}){note}")
    print("BENCH_JSON " + json.dumps({"figures": figures}))


def parse_bench_output(stdout: str) -> list[dict[str, Any]] | None:
    """The figures of the last ``BENCH_JSON {...}`` line, normalised to a list of dicts; None if absent."""
    for line in reversed(stdout.splitlines()):
        if not line.startswith("BENCH_JSON "):
            continue
        try:
            data = json.loads(line[len("BENCH_JSON ") :])
        except json.JSONDecodeError:
            return None
        if isinstance(data, dict) and isinstance(data.get("figures"), list):
            return [f if isinstance(f, dict) else {"name": str(f)} for f in data["figures"]]
        if isinstance(data, dict):
            return [
                dict(v, name=k) if isinstance(v, dict) else {"name": k, "median": v} for k, v in data.items()
            ]
        return None
    return None


def select_scripts(names: list[str] | None) -> set[str] | None:
    """The :data:`EXTERNAL_SCRIPTS` keys named by ``names`` (``bench_ros`` or ``bench_ros.py``); None: all.

    Raises:
        ValueError: a name that is not a script of the suite (the message lists them).

    """
    if names is None:
        return None
    by_name = {Path(rel).stem: rel for rel in EXTERNAL_SCRIPTS}
    unknown = [n for n in names if Path(n).stem not in by_name]
    if unknown:
        raise ValueError(f"no benchmark script {', '.join(unknown)} (scripts: {', '.join(by_name)})")
    return {by_name[Path(n).stem] for n in names}


def run_external(
    root: Path,
    quick: bool,
    timeout_s: float = 1200.0,
    only: set[str] | None = None,
    log: Any = None,
) -> dict[str, Any]:
    """Run each script of :data:`EXTERNAL_SCRIPTS` under ``root``; status, figures or raw output.

    A script reports its figures on a last ``BENCH_JSON {...}`` line (see :func:`parse_bench_output`).
    ``only``: the scripts to run (the others are reported as not selected); ``log`` gets a line as
    each script starts and ends.
    """
    out: dict[str, Any] = {}
    for rel, what in EXTERNAL_SCRIPTS.items():
        path = root / rel
        entry: dict[str, Any] = {"measures": what}
        if not path.is_file():
            entry["status"] = "not measured (script missing)"
        elif quick:
            entry["status"] = "not measured (--quick; `make bench` runs it)"
        elif only is not None and rel not in only:
            entry["status"] = "not measured (not selected: this run's `--scripts` left it out)"
        else:
            env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", ROS_DOMAIN_ID="63")
            env["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(root / "config" / "dds" / "loopback_profile.xml")
            env.pop("ROS_LOCALHOST_ONLY", None)
            env.setdefault("AMENT_PREFIX_PATH", sys.prefix)
            limit = EXTERNAL_TIMEOUTS_S.get(rel, timeout_s)
            if log is not None:
                log(f"bench:   {rel} ...")
            t0 = time.perf_counter()
            try:
                proc = subprocess.run(
                    [sys.executable, str(path)],
                    capture_output=True,
                    text=True,
                    env=env,
                    cwd=root,
                    timeout=limit,
                    check=False,
                )
            except subprocess.TimeoutExpired:
                entry["status"] = f"not measured (timed out after {limit:.0f} s)"
                out[rel] = entry
                continue
            entry["wall_s"] = time.perf_counter() - t0
            if log is not None:
                log(f"bench:   {rel} exit {proc.returncode} in {entry['wall_s']:.0f} s")
            figures = parse_bench_output(proc.stdout)
            if proc.returncode != 0:
                entry["status"] = f"failed (exit {proc.returncode})"
                entry["stderr_tail"] = proc.stderr.strip()[-800:]
            elif figures is not None:
                entry["status"] = "measured"
                entry["figures"] = figures
            else:
                entry["status"] = "measured (no BENCH_JSON line: the script's output is quoted)"
            entry["stdout"] = "\n".join(
                ln for ln in proc.stdout.splitlines() if not ln.startswith("BENCH_JSON ")
            )
        out[rel] = entry
    return out


def measured_at(entry: dict[str, Any]) -> str | None:
    """``COMMIT on DATE`` of the earlier run a carried script's ``entry`` comes from (None: this run's)."""
    origin = entry.get("carried_from")
    return f"{origin['commit']} on {origin['date_utc']}" if origin else None


def carry_forward(external: dict[str, Any], previous: dict[str, Any]) -> list[str]:
    """Fill the not-selected scripts of ``external`` from ``previous`` (an earlier suite's results).

    A script this run did not select takes the earlier run's entry when that run measured it; the
    entry keeps its figures and output and gains ``carried_from`` (the earlier run's commit and
    date), which the report and the targets table show. Scripts this run measured, and scripts the
    earlier run did not measure, are left alone. Returns the scripts carried, in suite order.
    """
    commit = str(previous.get("machine", {}).get("git_commit", "unknown commit"))
    date = str(previous.get("date_utc", "unknown date"))
    carried = []
    for rel, entry in external.items():
        old = previous.get("external", {}).get(rel)
        if not str(entry.get("status", "")).startswith("not measured (not selected"):
            continue
        if not isinstance(old, dict) or not str(old.get("status", "")).startswith("measured"):
            continue
        if old.get("carried_from"):  # carried twice: keep where it was measured
            external[rel] = dict(old)
        else:
            external[rel] = dict(old, carried_from={"commit": commit, "date_utc": date})
        carried.append(rel)
    return carried
