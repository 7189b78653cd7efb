"""``auv-homing sil SCENARIO [--set KEY=VALUE ...] [--param NODE.NAME=VALUE ...] [--record F.mcap] ...``.

Software in the loop: the scenario runs through the nodes as separate processes, the set
``launch/sil.launch.py`` starts (one description: :mod:`.processes`; ros2 launch is not on PyPI):
``simulator`` (the plant and sensors), ``usbl_driver`` (arrivals → TDOA) and ``controller`` (the
law), plus ``recorder`` with ``--record``. Every process gets
``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``, the package's loopback Fast DDS profile
(``config/dds/loopback_profile.xml``) and a private ``ROS_DOMAIN_ID`` (a free one is picked unless
``--domain-id`` is given), so nothing leaves the machine and nothing else on it is heard.

The runner writes, into a temporary folder, the array file and one parameter file per node from the
settings registry (:mod:`.sil_files`: the controller gets the scenario's law, supervision and
ping-check settings, the simulator the scenario and the ``--set`` items; ``--param NODE.NAME=VALUE``,
a YAML value validated by the registry before any process starts, sets or overrides one ROS
parameter of one node, e.g. ``--param controller.current_hold_timeout=5.0``);
it waits until the simulator ends the run (arrival or the scenario's time limit); then stops every
process it started (SIGINT, then SIGTERM, then SIGKILL), also on Ctrl-C or SIGTERM of the runner
itself or when a node dies. While it runs it prints its progress on stderr (sim time, real-time
factor, controller state; ``--progress``). It prints the summary of ``auv-homing simulate`` plus
``wall_time_s`` (wall time of the simulation loop), ``realtime_factor`` (simulated seconds per wall
second over that loop), ``total_wall_time_s`` (the whole command), every state the controller
passed through (``controller_states``) and the stalls (``stalls``).

Exit status: 0; 1 with ``--check`` when the vehicle did not arrive; 3 when a node stalled for the
controller's ``stall_timeout`` or longer (a wall-clock gap between simulation steps, or late
commands: the run then does not show what the nodes do on a vehicle); 2 for an error.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import random
import signal
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

from auv_homing_ros.commands.common import add_check_argument, add_scenario_arguments, print_summary
from auv_homing_ros.commands.processes import sil_environment, sil_nodes
from auv_homing_ros.commands.sil_files import SilOptions, write_run_files
from auv_homing_ros.errors import AuvHomingError, ConfigError
from auv_homing_ros.settings.scenario import load_scenario

__all__ = [
    "SilError",
    "SilOptions",
    "child_env",
    "node_command",
    "pick_domain",
    "register",
    "run",
    "run_sil",
    "write_run_files",
]

PACKAGE = "auv_homing_ros"
#: Exit status of a run in which a node stalled (see the module docstring).
STALLED = 3
#: Domain ids the runner picks from (Fast DDS on localhost allows up to 232).
DOMAIN_RANGE = range(150, 233)


class SilError(AuvHomingError):
    """The SIL run could not be completed (a node died, a timeout); the message says which."""


def node_command(executable: str) -> list[str]:
    """The command that starts ``executable`` the way ``ros2 run auv_homing_ros <exe>`` would.

    The ament index first (``<prefix>/lib/auv_homing_ros/<exe>`` of a colcon install), then the
    console script beside this Python (a pip install), else ``python -m auv_homing_ros.ros.entry <exe>``.
    """
    try:
        from ament_index_python.packages import PackageNotFoundError, get_package_prefix

        try:
            path = Path(get_package_prefix(PACKAGE)) / "lib" / PACKAGE / executable
            if path.is_file() and os.access(path, os.X_OK):
                return [str(path)]
        except (PackageNotFoundError, ValueError, KeyError, OSError):  # OSError: no AMENT_PREFIX_PATH
            pass
    except ImportError:  # pragma: no cover - ament_index_python comes with rclpy
        pass
    script = Path(sys.prefix) / "bin" / executable
    if script.is_file() and os.access(script, os.X_OK):
        return [str(script)]
    return [sys.executable, "-m", "auv_homing_ros.ros.entry", executable]


def _domain_in_use(domain: int) -> bool:
    """Whether a DDS participant (Fast DDS, participant 0) already listens on ``domain`` here."""
    port = 7400 + 250 * domain + 10  # the RTPS well-known unicast metatraffic port of participant 0
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        try:
            s.bind(("127.0.0.1", port))
        except OSError:
            return True
    return False


def pick_domain(exclude: set[int]) -> int:
    """A domain id from :data:`DOMAIN_RANGE` that no participant on this machine seems to use."""
    candidates = [d for d in DOMAIN_RANGE if d not in exclude]
    random.shuffle(candidates)
    for d in candidates:
        if not _domain_in_use(d):
            return d
    raise SilError("no free ROS domain id found in 150..232; give one with --domain-id")


def child_env(domain: int) -> dict[str, str]:
    """Environment of every node process: localhost discovery, loopback sockets, the private domain."""
    env = dict(os.environ)
    env.update(sil_environment())
    env.pop("ROS_LOCALHOST_ONLY", None)
    env["ROS_DOMAIN_ID"] = str(domain)
    env.setdefault("AMENT_PREFIX_PATH", sys.prefix)
    env["PYTHONUNBUFFERED"] = "1"
    env["RCUTILS_LOGGING_BUFFERED_STREAM"] = "0"
    env["RCUTILS_COLORIZED_OUTPUT"] = "0"
    return env


@dataclass
class NodeProcess:
    """One started node: its process and log file."""

    name: str
    proc: subprocess.Popen[bytes]
    log_path: Path
    log: TextIO = field(repr=False)

    def tail(self, lines: int = 15) -> str:
        """The last lines of its output."""
        self.log.flush()
        try:
            text = self.log_path.read_text(errors="replace").splitlines()
        except OSError:
            return ""
        return "\n".join(f"  {self.name}: {line}" for line in text[-lines:])

    def stop(self) -> int:
        """SIGINT, then SIGTERM after 10 s, then SIGKILL after 5 s more; the exit status."""
        for sig, grace in ((signal.SIGINT, 10.0), (signal.SIGTERM, 5.0), (signal.SIGKILL, 5.0)):
            if self.proc.poll() is not None:
                break
            try:
                self.proc.send_signal(sig)
                self.proc.wait(timeout=grace)
            except subprocess.TimeoutExpired:
                continue
            except ProcessLookupError:
                break
        code = self.proc.wait()
        self.log.close()
        return code


@dataclass
class SilRun:
    """The processes of one SIL run; :meth:`stop_all` ends every one of them."""

    domain: int
    workdir: Path
    nodes: list[NodeProcess] = field(default_factory=list)

    def start(self, name: str, params_file: Path) -> NodeProcess:
        """Start node ``name`` with its parameter file; output goes to ``<workdir>/<name>.log``."""
        log_path = self.workdir / f"{name}.log"
        log = log_path.open("w")
        cmd = [*node_command(name), "--ros-args", "--params-file", str(params_file)]
        proc = subprocess.Popen(
            cmd, env=child_env(self.domain), stdin=subprocess.DEVNULL, stdout=log, stderr=log
        )
        node = NodeProcess(name, proc, log_path, log)
        self.nodes.append(node)
        return node

    def stop_all(self) -> dict[str, int]:
        """Stop every node, the last started first; their exit statuses."""
        codes = {}
        for node in reversed(self.nodes):  # the recorder (first started) last, so it sees the end
            codes[node.name] = node.stop()
        return codes


@contextmanager
def _stop_signals_as_interrupt() -> Iterator[None]:
    """Treat SIGINT and SIGTERM as Ctrl-C while the run is going, so the ``finally`` stops the nodes.

    SIGINT even when the runner was started with it ignored (``&`` in a script): Python keeps an
    inherited SIG_IGN, and the runner would go on while the nodes it started stop on SIGINT in any
    case (:func:`auv_homing_ros.ros.stop.install`).
    """

    def handler(signum: int, frame: object) -> None:
        raise KeyboardInterrupt

    previous = {sig: signal.signal(sig, handler) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for sig, old in previous.items():
            signal.signal(sig, old)


def _wait_for_log(node: NodeProcess, text: str, timeout: float) -> None:
    """Wait until ``text`` appears in the node's log (it is up), or fail naming the node."""
    deadline = time.monotonic() + timeout
    while text not in node.log_path.read_text(errors="replace"):
        if node.proc.poll() is not None or time.monotonic() > deadline:
            raise SilError(f"{node.name} did not come up (status {node.proc.poll()}):\n{node.tail()}")
        time.sleep(0.05)


class _Progress:
    """Progress lines on stderr from the simulator's progress file (sim time, RTF, state, stalls)."""

    def __init__(self, path: Path, period: float) -> None:
        self.path = path
        self.period = period
        self._next = time.monotonic()
        self._state = ""
        self._stalls = 0

    def poll(self) -> None:
        if self.period <= 0.0:
            return
        try:
            p = json.loads(self.path.read_text())
        except (OSError, ValueError):
            return
        for stall in p["stalls"][self._stalls :]:
            print(f"sil: {_stall_text(stall)}", file=sys.stderr, flush=True)
        self._stalls = len(p["stalls"])
        now = time.monotonic()
        if p["phase"] != "running" or (now < self._next and p["controller_state"] == self._state):
            return
        self._next, self._state = now + self.period, p["controller_state"]
        print(
            f"sil: t = {p['t_s']:.1f} of {p['duration_s']:g} s, {p['realtime_factor']:.1f}x real time, "
            f"controller {p['controller_state'] or '-'}",
            file=sys.stderr,
            flush=True,
        )


def _stall_text(stall: dict[str, Any]) -> str:
    what = (
        "without a simulation step (the simulator stopped)"
        if stall["kind"] == "clock"
        else f"of late commands ({stall['late_commands']}: the controller or the driver stopped)"
    )
    return f"stall at t = {stall['t_s']:.2f} s: {stall['wall_s']:.2f} s wall {what}"


def _wait_for_end(run: SilRun, simulator: NodeProcess, deadline: float, progress: _Progress) -> None:
    while True:
        progress.poll()
        if simulator.proc.poll() is not None:
            return
        for node in run.nodes:
            if node is not simulator and node.proc.poll() is not None:
                raise SilError(
                    f"{node.name} exited with status {node.proc.returncode} during the run:\n{node.tail()}"
                )
        if time.monotonic() > deadline:
            raise SilError(f"the run did not end within --timeout; simulator output:\n{simulator.tail()}")
        time.sleep(0.1)


def run_sil(args: SilOptions) -> dict[str, Any]:
    """Run the scenario in the loop and return the summary (raises :class:`SilError`)."""
    if args.record and importlib.util.find_spec("auv_homing_ros.ros.recorder") is None:
        raise ConfigError("--record: the recorder node is not part of this installation")
    if args.record_arrivals and not args.record:
        raise ConfigError("--record-arrivals needs --record FILE.mcap")
    if args.no_lockstep and args.pipeline:
        raise ConfigError("--pipeline is a lockstep mode: it cannot be combined with --no-lockstep")
    if args.no_lockstep and args.rate <= 0.0:
        raise ConfigError(
            "--no-lockstep needs --rate > 0 (the simulator cannot pace a free-running loop at 0)"
        )
    if args.domain_id is not None and not 0 <= args.domain_id <= 232:
        raise ConfigError(f"--domain-id must be in 0..232, got {args.domain_id}")
    scn = load_scenario(args.scenario, list(args.overrides))
    t0 = time.monotonic()
    own = os.environ.get("ROS_DOMAIN_ID", "")
    domain = (
        args.domain_id if args.domain_id is not None else pick_domain({int(own)} if own.isdigit() else set())
    )
    with tempfile.TemporaryDirectory(prefix="auv_homing_sil_") as tmp:
        workdir = Path(args.log_dir).resolve() if args.log_dir else Path(tmp)
        workdir.mkdir(parents=True, exist_ok=True)
        (workdir / "summary.json").unlink(missing_ok=True)
        (workdir / "progress.json").unlink(missing_ok=True)
        launches = sil_nodes(args, workdir)
        run = SilRun(domain, workdir)
        try:
            with _stop_signals_as_interrupt():
                for launch in launches:
                    node = run.start(launch.executable, Path(launch.parameters[0]))
                    if launch.name == "recorder":  # it must see the run from its start
                        _wait_for_log(node, "recording to", 60.0)
                simulator = next(n for n in run.nodes if n.name == "simulator")
                pids = ", ".join(f"{n.name} (pid {n.proc.pid})" for n in run.nodes)
                print(f"sil: ROS_DOMAIN_ID={domain}; started {pids}", file=sys.stderr, flush=True)
                duration = float(scn.get("scenario.duration"))
                timeout = args.timeout if args.timeout is not None else 120.0 + 10.0 * duration
                _wait_for_end(
                    run, simulator, t0 + timeout, _Progress(workdir / "progress.json", args.progress)
                )
                if simulator.proc.returncode != 0:
                    raise SilError(
                        f"simulator exited with status {simulator.proc.returncode}:\n{simulator.tail()}"
                    )
                summary_path = workdir / "summary.json"
                if not summary_path.is_file():
                    raise SilError(f"the simulator wrote no summary:\n{simulator.tail()}")
                summary: dict[str, Any] = json.loads(summary_path.read_text())
        finally:
            codes = run.stop_all()
        bad = {name: code for name, code in codes.items() if code not in (0, -signal.SIGINT)}
        if bad:
            print(f"sil: warning: node exit status {bad}", file=sys.stderr)
    wall = summary.pop("sim_wall_time_s")
    summary.pop("sim_realtime_factor", None)
    summary["wall_time_s"] = wall
    summary["realtime_factor"] = summary["t_end_s"] / wall if wall > 0 else None
    summary["total_wall_time_s"] = time.monotonic() - t0
    summary["ros_domain_id"] = domain
    if args.record:
        summary["record"] = str(Path(args.record).resolve())
    return summary


def run(args: argparse.Namespace) -> int:
    """Run SIL, print the summary; the exit status of the module docstring."""
    options = SilOptions.from_args(args)
    summary = run_sil(options)
    print_summary(summary, args.json)
    if not args.json:
        print(
            f"SIL: {summary['wall_time_s']:.1f} s wall for {summary['t_end_s']:.1f} s simulated "
            f"({summary['realtime_factor']:.1f}x real time); controller states: "
            + " -> ".join(summary["controller_states"])
        )
    stalls = summary["stalls"]
    if stalls:
        longest = max(s["wall_s"] for s in stalls)
        print(
            f"sil: error: {len(stalls)} stall(s), the longest {longest:.2f} s wall (at least the "
            "controller's stall_timeout): the run does not show what the nodes do on a vehicle",
            file=sys.stderr,
        )
        return STALLED
    if options.check and not summary["arrived"]:
        print("sil: check failed: the vehicle did not arrive", file=sys.stderr)
        return 1
    return 0


def register(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Add the ``sil`` sub-command."""
    p = sub.add_parser(
        "sil", help="run a scenario through the ROS nodes (software in the loop)", description=__doc__
    )
    add_scenario_arguments(p)
    p.add_argument(
        "--param",
        dest="params",
        action="append",
        default=[],
        metavar="NODE.NAME=VALUE",
        help="set a ROS parameter of one node (YAML value; doubles need a decimal point), e.g. "
        "--param controller.current_hold_timeout=5.0",
    )
    p.add_argument("--record", metavar="FILE.mcap", help="record every topic to this MCAP file")
    p.add_argument(
        "--record-arrivals",
        action="store_true",
        help="with --record: record usbl/arrivals but not usbl/tdoa, about 2/3 of a log (auv-homing rerun "
        "rebuilds the TDOAs from the arrivals with the driver's ping check)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object with the results")
    p.add_argument(
        "--start-delay",
        type=float,
        default=0.0,
        metavar="SECONDS",
        help="wall seconds from when the simulator sees every endpoint matched to t = 0 (at least 0.5), so "
        "that subscribers started with the run (a test's probe) are discovered before it begins (with "
        "--record the run also waits until the recorder has subscribed to every topic)",
    )
    p.add_argument(
        "--range",
        action="store_true",
        help="the simulator also publishes usbl/range (as a transponder would): the controller slows "
        "down near the pinger and declares arrival by range",
    )
    p.add_argument(
        "--rate",
        type=float,
        default=0.0,
        help="real-time factor the simulator paces to (sim s per wall s); 0 (default): as fast as the "
        "lock-stepped loop runs",
    )
    p.add_argument(
        "--frames",
        choices=("ned_frd", "enu_flu"),
        default="ned_frd",
        help="frame_convention of every node (default ned_frd)",
    )
    p.add_argument(
        "--domain-id", type=int, help="ROS_DOMAIN_ID of the nodes (default: a free one in 150..232)"
    )
    p.add_argument(
        "--timeout", type=float, help="wall-time limit of the run [s] (default 120 + 10 x duration)"
    )
    p.add_argument(
        "--no-lockstep",
        action="store_true",
        help="let the simulator run free at --rate instead of waiting for each command",
    )
    p.add_argument(
        "--pipeline",
        action="store_true",
        help="lockstep with one step of command delay: the simulator integrates with the previous "
        "sample's wrench while the controller computes the next (faster on several cores)",
    )
    p.add_argument("--log-dir", metavar="DIR", help="keep the generated files and node logs in DIR")
    p.add_argument(
        "--executor",
        choices=("single", "events"),
        default="single",
        help="rclpy executor of every node (default single, as on a vehicle; events: rclpy's experimental "
        "EventsExecutor, less CPU per message)",
    )
    p.add_argument(
        "--progress",
        type=float,
        default=5.0,
        metavar="SECONDS",
        help="print the progress on stderr every SECONDS of wall time and on state changes (0: never)",
    )
    add_check_argument(p)
    p.set_defaults(func=run)
