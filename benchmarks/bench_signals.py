"""Stop requests against the five node processes: start, run 0.1–3 s, SIGINT or SIGTERM, wait.

Each cycle starts one node executable as a vehicle stack would (its shipped parameter file, the
``executor`` parameter set to ``single`` or ``events``), sends the signal a uniformly drawn 0.1–3 s
after the start (so some land during start-up, before the node's own stop handling is installed),
and waits up to ``EXIT_LIMIT_S`` for the process to end. A cycle passes when the process is gone
within the limit with status 0, or with the signal's own status (killed by the signal's default
action, or ``128 + signal``) when the signal landed before start-up; and its output holds no Python
traceback and no fatal-error or core-dump report (``faulthandler`` is on in every node).

The ``player`` has no executor (playback runs in its main thread): it is measured once per signal,
replaying a small generated log with ``--loop``. Every node kind runs in its own ROS domain, the
kinds side by side (``--workers``), all on loopback discovery.

Prints a table per node, signal and executor and ``BENCH_JSON {...}``.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import signal
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[1]
EXIT_LIMIT_S = 10.0
#: Time [s] a process that did not stop gets to print its stacks after SIGABRT.
ABORT_WAIT_S = 5.0
DELAY_S = (0.1, 3.0)
NODES = ("usbl_driver", "controller", "simulator", "recorder", "player")
EXECUTORS = ("single", "events")
SIGNALS = {"SIGINT": signal.SIGINT, "SIGTERM": signal.SIGTERM}
#: Output that a clean stop never prints.
CRASH_MARKS = ("Traceback (most recent call last)", "Fatal Python error", "Segmentation fault", "core dumped")
#: faulthandler's report of the SIGABRT a node that did not stop in time gets.
ABORTED = "Fatal Python error: Aborted"
#: The first domain of the cycles; node kind k uses ``DOMAIN_BASE + k``.
DOMAIN_BASE = 170


def _env(domain: int) -> dict[str, str]:
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", ROS_DOMAIN_ID=str(domain))
    env.pop("ROS_LOCALHOST_ONLY", None)
    env.setdefault("AMENT_PREFIX_PATH", sys.prefix)
    env["PYTHONUNBUFFERED"] = "1"
    env["PYTHONFAULTHANDLER"] = "1"  # stacks on a crash, or on the SIGABRT sent to a hung process
    return env


def _timeline(path: Path) -> Path:
    """A 5 s log of ``controller/state`` at 10 Hz for the player to loop over."""
    from rclpy.serialization import serialize_message
    from std_msgs.msg import String

    from auv_homing_ros.interfaces import topics
    from auv_homing_ros.log.writer import McapLogWriter

    with McapLogWriter(path) as writer:
        writer.add_topic(topics.CONTROLLER_STATE.fqn, topics.CONTROLLER_STATE.type)
        for i in range(50):
            writer.write(
                topics.CONTROLLER_STATE.fqn, serialize_message(String(data="homing")), i * 100_000_000
            )
    return path


def _argv(node: str, executor: str, work: Path, cycle: int) -> list[str]:
    exe = str(Path(sys.prefix) / "bin" / node)
    if node == "player":
        return [exe, str(work / "timeline.mcap"), "--loop"]
    argv = [exe, "--ros-args"]
    shipped = REPO / "config" / f"{node}.yaml"
    if shipped.is_file():
        argv += ["--params-file", str(shipped)]
    params = {"executor": executor}
    if node == "recorder":
        params["output"] = str(work / f"recorder_{executor}_{cycle}.mcap")
    return argv + [a for k, v in params.items() for a in ("-p", f"{k}:={v}")]


def where(text: str) -> str:
    """Where a traceback was raised: ``package`` when a statement of the package's modules raised it,
    else ``start-up`` (the interpreter's own start-up: ``site``, the console script's import line or
    a module being loaded before the package's first statement ran); empty without a traceback. A
    hung node's stacks after the SIGABRT it got are not a traceback of the cycle."""
    text = text.split(ABORTED)[0]  # what a hung node printed before the SIGABRT sent to it
    if CRASH_MARKS[0] not in text and CRASH_MARKS[1] not in text:
        return ""
    frames = [line for line in text.splitlines() if line.lstrip().startswith('File "')]
    # Line 0: the module was being loaded, before its first statement ran.
    return "package" if any("/auv_homing_ros/" in f and ", line 0," not in f for f in frames) else "start-up"


def clean(status: int, exit_s: float | None, exited_before_signal: bool, crash: list[str], sig: int) -> bool:
    """Whether a cycle passes: gone within the limit after the signal, status 0 or the signal's own
    (its default action, or ``128 + sig`` from a shell-like handler), no crash report in the output."""
    if exited_before_signal or exit_s is None or exit_s > EXIT_LIMIT_S or crash:
        return False
    return status in (0, -sig, 128 + sig)


def cycle(
    node: str, executor: str, sig_name: str, delay: float, domain: int, work: Path, i: int
) -> dict[str, Any]:
    """One start → ``delay`` → signal → exit; the outcome."""
    out_path = work / f"{node}_{executor}_{sig_name}_{i}.out"
    sig = SIGNALS[sig_name]
    with out_path.open("w+") as out:
        proc = subprocess.Popen(
            _argv(node, executor, work, i),
            env=_env(domain),
            stdin=subprocess.DEVNULL,
            stdout=out,
            stderr=subprocess.STDOUT,
        )
        time.sleep(delay)
        early_exit = proc.poll()
        t0 = time.monotonic()
        if early_exit is None:
            proc.send_signal(sig)
        try:
            status = proc.wait(timeout=EXIT_LIMIT_S)
            exit_s: float | None = time.monotonic() - t0
        except subprocess.TimeoutExpired:
            # SIGABRT first: faulthandler (on from the interpreter's start, PYTHONFAULTHANDLER) prints
            # every thread's stack, which says where the process hung; then our own child, by pid.
            proc.send_signal(signal.SIGABRT)
            try:
                proc.wait(timeout=ABORT_WAIT_S)
            except subprocess.TimeoutExpired:
                proc.kill()
            status, exit_s = proc.wait(), None
        out.seek(0)
        text = out.read()
    out_path.unlink()
    for leftover in work.glob(f"recorder_{executor}_{i}.mcap*"):
        leftover.unlink()
    crash = [m for m in CRASH_MARKS if m in text]
    ok = clean(status, exit_s, early_exit is not None, crash, sig)
    return {
        "node": node,
        "executor": executor,
        "signal": sig_name,
        "delay_s": delay,
        "status": status,
        "exit_s": exit_s,
        "exited_before_signal": early_exit is not None,
        "crash": crash,
        "where": where(text),
        "ok": ok,
        "output": "" if ok else text[-6000:],
    }


def configs(node: str, signals: tuple[str, ...] = tuple(SIGNALS)) -> list[tuple[str, str]]:
    """(executor, signal) pairs measured for ``node`` (the player has no executor)."""
    executors = ("single",) if node == "player" else EXECUTORS
    return [(e, s) for e in executors for s in signals]


def run_node_kind(
    node: str,
    cycles: int,
    domain: int,
    work: Path,
    seed: int,
    delays: tuple[float, float] = DELAY_S,
    signals: tuple[str, ...] = tuple(SIGNALS),
) -> list[dict[str, Any]]:
    """Every cycle of one node kind, its configurations interleaved, in one domain."""
    rng = random.Random(seed)
    jobs = [(e, s, i) for i in range(cycles) for e, s in configs(node, signals)]
    rows = []
    for n, (e, s, i) in enumerate(jobs, 1):
        rows.append(cycle(node, e, s, rng.uniform(*delays), domain, work, i))
        if n % 50 == 0:
            print(f"  {node}: {n}/{len(jobs)} cycles", file=sys.stderr, flush=True)
    return rows


def summarise(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Counts and the slowest exit of one (node, signal, executor) group."""
    times = [r["exit_s"] for r in rows if r["exit_s"] is not None]
    sig = SIGNALS[rows[0]["signal"]]
    return {
        "cycles": len(rows),
        "ok": sum(r["ok"] for r in rows),
        "status_0": sum(r["status"] == 0 for r in rows),
        "signal_status": sum(r["status"] in (-sig, 128 + sig) for r in rows),
        "other_status": sorted({r["status"] for r in rows if r["status"] not in (0, -sig, 128 + sig)}),
        "not_gone": sum(r["exit_s"] is None for r in rows),
        "crash": sum(bool(r["crash"]) for r in rows),
        "traceback_in_package": sum(r["where"] == "package" for r in rows),
        "traceback_in_start_up": sum(r["where"] == "start-up" for r in rows),
        "exited_before_signal": sum(r["exited_before_signal"] for r in rows),
        "max_exit_s": max(times, default=float("nan")),
        "median_exit_s": sorted(times)[len(times) // 2] if times else float("nan"),
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cycles", type=int, default=200, help="cycles per node, signal and executor")
    ap.add_argument("--workers", type=int, default=len(NODES), help="node kinds measured side by side")
    ap.add_argument("--nodes", nargs="+", choices=NODES, default=list(NODES))
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument(
        "--delays",
        nargs=2,
        type=float,
        default=list(DELAY_S),
        metavar=("LO", "HI"),
        help="range [s] the signal's delay after the start is drawn from (default: %(default)s); "
        "a range near 0 measures signals during start-up",
    )
    ap.add_argument("--signals", nargs="+", choices=list(SIGNALS), default=list(SIGNALS))
    args = ap.parse_args(argv)
    delays = (args.delays[0], args.delays[1])
    if not 0.0 <= delays[0] <= delays[1]:
        ap.error(f"--delays: need 0 <= LO <= HI, got {delays[0]:g} {delays[1]:g}")
    # A process started in the background inherits SIGINT ignored, and so would every node it starts:
    # a SIGINT before the node's own handler would then be lost. Start them with the default.
    signal.signal(signal.SIGINT, signal.default_int_handler)

    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="bench_signals_") as tmp:
        work = Path(tmp)
        _timeline(work / "timeline.mcap")
        with ThreadPoolExecutor(args.workers) as pool:
            futures = [
                pool.submit(
                    run_node_kind,
                    node,
                    args.cycles,
                    DOMAIN_BASE + k,
                    work,
                    args.seed + k,
                    delays,
                    tuple(args.signals),
                )
                for k, node in enumerate(args.nodes)
            ]
            rows = [r for f in futures for r in f.result()]
    wall = time.perf_counter() - t0

    groups: dict[tuple[str, str, str], list[dict[str, Any]]] = {}
    for r in rows:
        groups.setdefault((r["node"], r["signal"], r["executor"]), []).append(r)
    summary = {k: summarise(v) for k, v in groups.items()}

    print(
        f"{len(rows)} cycles in {wall:.0f} s ({args.workers} node kinds side by side); signal "
        f"{delays[0]:g}-{delays[1]:g} s after the start, exit limit {EXIT_LIMIT_S:g} s"
    )
    header = (
        "node         signal   executor  ok/cycles  status 0  signal's  other  not gone  crash  "
        "max exit  tracebacks (package / start-up)"
    )
    print(header)
    for (node, sig, ex), s in sorted(summary.items()):
        print(
            f"{node:12} {sig:8} {ex:9} {s['ok']:4}/{s['cycles']:<4}  {s['status_0']:8}  "
            f"{s['signal_status']:8}  {len(s['other_status']):5}  {s['not_gone']:8}  {s['crash']:5}  "
            f"{s['max_exit_s']:7.2f} s  {s['traceback_in_package']} / {s['traceback_in_start_up']}"
        )
    # The cycles that say most first: not gone within the limit, then a traceback in the package.
    failed = sorted(
        (r for r in rows if not r["ok"]), key=lambda r: (r["exit_s"] is not None, r["where"] != "package")
    )
    for r in failed[:10]:
        print(
            f"\nFAILED {r['node']} {r['executor']} {r['signal']} after {r['delay_s']:.2f} s: "
            f"status {r['status']}, exit {r['exit_s']}, crash marks {r['crash']}, "
            f"exited before the signal {r['exited_before_signal']}, traceback in: {r['where'] or '-'}"
        )
        print("  " + r["output"].replace("\n", "\n  "))

    figures: list[dict[str, Any]] = []
    for node in args.nodes:
        for sig in SIGNALS:
            single = summary.get((node, sig, "single"))
            if single is None:
                continue
            events = summary.get((node, sig, "events"))
            figure: dict[str, Any] = {
                "name": f"{node} {sig}: cycles clean (gone within {EXIT_LIMIT_S:g} s, status 0 or the "
                "signal's, no traceback or crash), default executor",
                "median": single["ok"],
                "unit": f"of {single['cycles']}",
                "target": "all",
                "met": single["ok"] == single["cycles"],
                "note": f"status 0: {single['status_0']}, signal's status: {single['signal_status']}, "
                f"slowest exit {single['max_exit_s']:.2f} s",
            }
            if events is not None:
                figure["baseline"] = {
                    "EventsExecutor": f"{events['ok']} of {events['cycles']} clean (status 0: "
                    f"{events['status_0']}, crashes {events['crash']}, "
                    f"slowest exit {events['max_exit_s']:.2f} s)"
                }
            figures.append(figure)
    print(
        "BENCH_JSON "
        + json.dumps({"figures": figures, "summary": {"/".join(k): v for k, v in summary.items()}})
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
