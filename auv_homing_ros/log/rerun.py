"""Offline re-run: a log's inputs through the controller node's supervisor and law, against its wrench.

The re-run does what the ``controller`` node does, without ROS: one
:class:`~auv_homing_ros.supervision.supervisor.Supervisor` (validation, between-pings rotation with
the attitude history, the current filter, slow-down, timeouts, arrival) around the law of eqs. 11
and 13, one supervisor call per logged message, the node's receipt stamps, held pings (the newest
TDOA handed over after the next AHRS sample or at a command), decimation and sim-time watchdog
(:mod:`~auv_homing_ros.supervision.feed`) and the supervisor's stamp rule (future stamps, backward
jumps, ``max_fix_age``) with the receipt time on the node's clock, in the order and on the clock the
node saw:

- order: the senders' source timestamps (``publish_time``). The processes of a run share the
  system clock, and in lockstep SIL every step is one causal chain (``/clock``, DVL, ping, the
  driver's TDOA, AHRS, wrench), so this is the order the controller received them in;
- time: with ``/clock`` in the log, the supervisor time of a message is the last ``/clock`` sent
  before it (the controller's sim time); otherwise the recorder's receive time (``log_time``);
- a log without ``usbl/tdoa`` has its TDOAs rebuilt from ``usbl/arrivals`` by the driver's ping
  check (the accepted fit's Δ_eq, which is what the driver publishes); with
  ``usbl.direction_source: direction`` the pings are the logged ``usbl/direction`` fixes;
- the controller's node-only parameters (the sensors' frame ids and mountings, ``control_rate``…)
  are the registry defaults unless given (``params``), as the run had them.

Not replayable (the re-run's array is the scenario's or the first logged ``usbl/geometry``): a
``usbl/geometry`` that changes during the run (the node's ``safe`` until it matches again), and the
node's steady-clock watchdog commands (and the held ping such a command takes).

Each command is paired with the logged wrench of the same stamp and compared per axis. At the first
difference the report says which command, what the controller's state was, which inputs came
since the previous command, and whether leaving out one of them (a message the controller did not
get, or got after the AHRS sample) reproduces the logged command.
"""

from __future__ import annotations

import bisect
import copy
import math
import os
from collections import defaultdict, deque
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from auv_homing_ros.errors import LogFileError
from auv_homing_ros.interfaces.topics import CONTROLLER_WRENCH, USBL_ARRIVALS, USBL_DIRECTION, USBL_TDOA
from auv_homing_ros.log.reader import LogReader
from auv_homing_ros.log.replay import (
    ControllerSettings,
    Event,
    Replay,
    Tick,
    controller_settings,
    events_of,
    rebuild_tdoa,
)
from auv_homing_ros.log.streams import (
    LoggedStreams,
    find_topics,
    read_streams,
)

__all__ = ["AXES", "AxisComparison", "RerunResult", "compare", "format_rerun", "rerun", "rerun_streams"]

AXES = (("tau_u", "N"), ("tau_q", "N·m"), ("tau_r", "N·m"))


# --------------------------------------------------------------------------------------------------
# Result


@dataclass(frozen=True)
class AxisComparison:
    """Recomputed minus logged command on one axis.

    Attributes:
        name: ``tau_u``, ``tau_q`` or ``tau_r``. unit: N or N·m.
        max_abs: largest |difference|. rms: RMS difference (same unit).
        max_rel: max_abs over the axis' largest |logged| value (0 if both are 0).
        t_max_s: when the largest difference occurs, s from the log start.
        first_divergence_s: first time the relative difference exceeds ``rel_tol`` (None: never).

    """

    name: str
    unit: str
    max_abs: float
    rms: float
    max_rel: float
    t_max_s: float
    first_divergence_s: float | None


@dataclass
class RerunResult:
    """Outcome of :func:`rerun`.

    Attributes:
        log: the file. topics: role → topic. convention: frames used to read the messages.
        array_source: where the USBL geometry came from. overrides: the ``--set`` values applied.
        tdoa_source: the pings: ``usbl/tdoa``, ``usbl/arrivals`` (rebuilt by the ping check) or
            ``usbl/direction`` (``usbl.direction_source: direction``).
        clock: ``/clock`` (sim time) or ``receive time``.
        t_s: (K,) times of the paired wrenches, s from the log start. logged, recomputed: (K, 3).
        stamp_s: (K,) header stamps of the paired wrenches, the controller's clock [s].
        z2, z3, V1, V3: the law's error variables of the re-run commands (NaN for a zero command).
        d: (K, 3) the direction to the pinger the law used, body FRD (NaN for a zero command).
        skipped: logged wrenches the re-run made no command for (not compared), but ``stalled`` and
            ``exit_zero``.
        stalled: logged zero wrenches sent ``stall_timeout`` wall seconds or more after the AHRS sample
            before them, under sim time: the node's stall watchdog (no AHRS message: the simulator
            stopped, e.g. at the end of a run), which runs on the steady clock and cannot be replayed.
        extra: re-run commands without a logged wrench. rel_tol: the divergence threshold.
        axes: per-axis comparisons. explanation: the report of the first difference (empty: none).

    """

    log: Path
    topics: dict[str, str]
    convention: str
    array_source: str
    overrides: tuple[str, ...]
    t_s: np.ndarray
    logged: np.ndarray
    recomputed: np.ndarray
    stamp_s: np.ndarray
    z2: np.ndarray
    z3: np.ndarray
    V1: np.ndarray
    V3: np.ndarray
    d: np.ndarray
    skipped: int
    rel_tol: float
    tdoa_source: str = USBL_TDOA.name
    clock: str = "/clock"
    extra: int = 0
    stalled: int = 0
    exit_zero: int = 0
    """1 when the log ends with the zero wrench the controller sends on its way out (not replayable)."""
    axes: tuple[AxisComparison, ...] = field(default=())
    explanation: tuple[str, ...] = ()

    def to_dict(self) -> dict[str, Any]:
        """Return the result as JSON-ready data (no per-sample arrays)."""
        return {
            "log": str(self.log),
            "topics": self.topics,
            "frame_convention": self.convention,
            "array_source": self.array_source,
            "overrides": list(self.overrides),
            "tdoa_source": self.tdoa_source,
            "clock": self.clock,
            "compared": int(self.t_s.shape[0]),
            "skipped": self.skipped,
            "stalled": self.stalled,
            "exit_zero": self.exit_zero,
            "extra": self.extra,
            "rel_tol": self.rel_tol,
            "axes": {
                a.name: {
                    "unit": a.unit,
                    "max_abs": a.max_abs,
                    "rms": a.rms,
                    "max_rel": a.max_rel,
                    "t_max_s": a.t_max_s,
                    "first_divergence_s": a.first_divergence_s,
                }
                for a in self.axes
            },
            "explanation": list(self.explanation),
        }


def compare(
    t_s: np.ndarray, logged: np.ndarray, recomputed: np.ndarray, rel_tol: float
) -> tuple[AxisComparison, ...]:
    """Per-axis comparison of (K, 3) logged and recomputed commands at times ``t_s`` (s)."""
    out = []
    diff = recomputed - logged
    for k, (name, unit) in enumerate(AXES):
        d = diff[:, k]
        scale = float(np.max(np.abs(logged[:, k]))) if logged.shape[0] else 0.0
        absd = np.abs(d)
        i_max = int(np.argmax(absd)) if absd.size else 0
        max_abs = float(absd[i_max]) if absd.size else 0.0
        if scale > 0:
            rel = absd / scale
            max_rel = max_abs / scale
        else:  # an axis logged as all zeros: any difference is a full divergence
            rel = np.where(absd > 0, np.inf, 0.0)
            max_rel = 0.0 if max_abs == 0 else float("inf")
        diverged = np.nonzero(rel > rel_tol)[0]
        out.append(
            AxisComparison(
                name=name,
                unit=unit,
                max_abs=max_abs,
                rms=float(np.sqrt(np.mean(d**2))) if d.size else 0.0,
                max_rel=max_rel,
                t_max_s=float(t_s[i_max]) if t_s.size else 0.0,
                first_divergence_s=float(t_s[diverged[0]]) if diverged.size else None,
            )
        )
    return tuple(out)


# --------------------------------------------------------------------------------------------------
# Running it


def rerun(
    path: str | os.PathLike[str],
    *,
    scenario: str | os.PathLike[str] = "paper_section6",
    overrides: Sequence[str] = (),
    convention: str | None = None,
    rel_tol: float = 1e-6,
    tdoa_from_arrivals: bool = False,
    params: Mapping[str, Any] | None = None,
) -> RerunResult:
    """Re-run the controller on a log and compare with the logged wrench (see the module docstring).

    Args:
        path: the MCAP log.
        scenario: scenario name or file giving the vehicle, the controller's settings and (if the log
            has no ``usbl/geometry``) the array.
        overrides: ``section.key=value`` overrides, e.g. ``controller.k2=0.05``.
        convention: ``ned_frd`` or ``enu_flu`` frames of the messages (None: infer).
        rel_tol: relative difference above which the commands count as diverged.
        tdoa_from_arrivals: rebuild the TDOAs from ``usbl/arrivals`` even when ``usbl/tdoa`` is logged.
        params: the controller's node-only parameters of the run (``sil --param controller.NAME``):
            the sensors' mountings, ``control_rate``…; the registry defaults otherwise.

    Raises:
        LogFileError: unreadable log, missing topics, or no wrench to compare.
        ConfigError: a bad scenario or override.

    """
    with LogReader(path) as reader:
        topics = find_topics(reader)
        if tdoa_from_arrivals:
            if USBL_ARRIVALS.name not in topics:
                raise LogFileError(
                    f"{reader.path} has no {USBL_ARRIVALS.name} topic to rebuild the TDOAs from"
                )
            topics.pop(USBL_TDOA.name, None)
        streams = read_streams(reader, topics, convention)
    return rerun_streams(
        Path(path), topics, streams, scenario=scenario, overrides=overrides, rel_tol=rel_tol, params=params
    )


def _differs(logged: np.ndarray, recomputed: np.ndarray, scale: np.ndarray, rel_tol: float) -> bool:
    d = np.abs(recomputed - logged)
    return bool(np.any(np.where(scale > 0, d > rel_tol * scale, d > 0)))


def rerun_streams(
    path: Path,
    topics: dict[str, str],
    streams: LoggedStreams,
    *,
    scenario: str | os.PathLike[str] = "paper_section6",
    overrides: Sequence[str] = (),
    rel_tol: float = 1e-6,
    params: Mapping[str, Any] | None = None,
) -> RerunResult:
    """Re-run on streams already read with :func:`read_streams` (see :func:`rerun`)."""
    settings = controller_settings(scenario, overrides, streams.geometry, params, streams.convention)
    direction = settings.supervision.direction_source == "direction"
    if direction and not streams.has("direction"):
        raise LogFileError(
            f"{path}: the settings take pings from {USBL_DIRECTION.name} (usbl.direction_source), "
            "which the log does not have"
        )
    rebuilt = 0 if direction else rebuild_tdoa(streams, settings.ping_check, settings.array)
    if not direction and not streams.has("tdoa"):
        raise LogFileError(
            f"{path}: the settings take pings from {USBL_TDOA.name}, which the log does not have (nor "
            f"{USBL_ARRIVALS.name}); a log of usbl/direction needs --set usbl.direction_source=direction"
        )
    sim_time = bool(streams.clock)
    events = events_of(streams)
    replay = Replay(settings, sim_time)
    for n, event in enumerate(events):
        replay.feed(n, event)
    # Pair each logged wrench with the re-run command of the same stamp (in order, per stamp).
    commands: dict[int, deque[int]] = defaultdict(deque)
    for n, c in enumerate(replay.commands):
        commands[c.stamp_ns].append(n)
    pairs: list[tuple[int, int]] = []  # (logged index, command index)
    skipped = stalled = exit_zero = 0
    ahrs_sent = sorted(i.publish_ns for i in streams.inputs if i.role == "ahrs")
    stall_ns = round(settings.stall_timeout * 1e9)
    for k, (_, pub, stamp_ns, tau) in enumerate(streams.wrench):
        if commands[stamp_ns]:
            pairs.append((k, commands[stamp_ns].popleft()))
            continue
        before = bisect.bisect_left(ahrs_sent, pub)
        quiet = pub - ahrs_sent[before - 1] if before else pub
        if k == len(streams.wrench) - 1 and not np.any(tau):
            exit_zero = 1  # the controller's last message, on every way out (ros/controller.py)
        elif sim_time and not np.any(tau) and quiet >= stall_ns:
            stalled += 1
        else:
            skipped += 1
    if not pairs:
        raise LogFileError(
            f"{path}: no {CONTROLLER_WRENCH.name} message the re-run could pair; nothing to compare"
        )
    logged = np.array([streams.wrench[k][3] for k, _ in pairs])
    recomputed = np.array([replay.commands[c].tau for _, c in pairs])
    outs = [replay.commands[c].out for _, c in pairs]
    nan = math.nan
    result = RerunResult(
        log=path,
        topics=topics,
        convention=streams.convention,
        array_source=settings.array_source,
        overrides=tuple(overrides),
        t_s=np.array([(streams.wrench[k][0] - streams.start_ns) * 1e-9 for k, _ in pairs]),
        logged=logged,
        recomputed=recomputed,
        stamp_s=np.array([streams.wrench[k][2] * 1e-9 for k, _ in pairs]),
        z2=np.array([o.z2 if o is not None else nan for o in outs], dtype=float),
        z3=np.array([o.z3 if o is not None else (nan, nan) for o in outs], dtype=float).reshape(-1, 2),
        V1=np.array([o.V1 if o is not None else nan for o in outs], dtype=float),
        V3=np.array([o.V3 if o is not None else nan for o in outs], dtype=float),
        d=np.array([o.d if o is not None else (nan, nan, nan) for o in outs], dtype=float).reshape(-1, 3),
        skipped=skipped,
        rel_tol=rel_tol,
        tdoa_source=(
            USBL_DIRECTION.name
            if direction
            else f"{USBL_ARRIVALS.name} ({rebuilt} rebuilt)"
            if rebuilt
            else USBL_TDOA.name
        ),
        clock="/clock (sim time)" if sim_time else "receive time (log_time)",
        extra=len(replay.commands) - len(pairs),
        stalled=stalled,
        exit_zero=exit_zero,
    )
    result.axes = compare(result.t_s, logged, recomputed, rel_tol)
    scale = np.max(np.abs(logged), axis=0)
    first = next((i for i in range(len(pairs)) if _differs(logged[i], recomputed[i], scale, rel_tol)), None)
    if first is not None:
        result.explanation = _explain(streams, settings, events, replay, pairs, first, scale, rel_tol)
    elif skipped or result.extra:
        result.explanation = (
            f"{skipped} logged wrench(es) without a re-run command of the same stamp and {result.extra} "
            "re-run command(s) without a logged wrench (a lost message, or a command of the node's "
            "steady-clock watchdog, which a log cannot replay)",
        )
    return result


# --------------------------------------------------------------------------------------------------
# Explaining a difference


def _describe(streams: LoggedStreams, events: list[Event], n: int) -> str:
    """One event in words: what, its stamp, and the supervisor time it was taken at."""
    e = events[n]
    if isinstance(e, Tick):
        return f"/clock {e.ns * 1e-9:.3f} s"
    stamp = "" if math.isnan(e.stamp) else f" stamped {e.stamp:.3f} s"
    if streams.clock:
        clock = next((x.ns for x in reversed(events[:n]) if isinstance(x, Tick)), 0)
        return f"{e.role}{stamp} at sim time {clock * 1e-9:.3f} s"
    return f"{e.role}{stamp} received at log +{(e.log_ns - streams.start_ns) * 1e-9:.3f} s"


def _state_at(streams: LoggedStreams, publish_ns: int) -> str:
    word = "-"
    for _, pub, w in streams.states:
        if pub > publish_ns:
            break
        word = w
    return word


def _explain(
    streams: LoggedStreams,
    settings: ControllerSettings,
    events: list[Event],
    replay: Replay,
    pairs: list[tuple[int, int]],
    first: int,
    scale: np.ndarray,
    rel_tol: float,
) -> tuple[str, ...]:
    """Lines of the report about the first paired command that differs (see the module docstring)."""
    k, c = pairs[first]
    log_ns, pub_ns, stamp_ns, tau_logged = streams.wrench[k]
    cmd = replay.commands[c]
    previous = replay.commands[c - 1].event if c > 0 else -1
    step = list(range(previous + 1, cmd.event + 1))
    fmt = np.array2string
    at = (log_ns - streams.start_ns) * 1e-9
    lines = [
        f"first difference: the wrench stamped {stamp_ns * 1e-9:.3f} s (log +{at:.3f} s, command {c + 1} "
        "of the re-run)",
        f"  logged   tau = {fmt(tau_logged, precision=6)}; controller/state then: "
        f"{_state_at(streams, pub_ns)}",
        f"  re-run   tau = {fmt(cmd.tau, precision=6)}; state {cmd.state}: {cmd.reason}",
        "  inputs since the previous command: "
        + (", ".join(_describe(streams, events, i) for i in step) or "none"),
    ]
    # Replay again up to the previous command, then the step without each of its inputs in turn.
    base = Replay(settings, replay.sim_time)
    for n in range(previous + 1):
        base.feed(n, events[n])
    found = []
    for skip in step:
        if isinstance(events[skip], Tick) or skip == cmd.event:
            continue
        trial = copy.deepcopy(base)
        for n in step:
            if n != skip:
                trial.feed(n, events[n])
        made = [t for t in trial.commands[len(base.commands) :] if t.stamp_ns == stamp_ns]
        if made and not _differs(tau_logged, made[0].tau, scale, rel_tol):
            found.append(skip)
    if found:
        lines += [
            f"  explained: without {_describe(streams, events, i)} the re-run gives the logged command: the "
            "controller did not have it when it commanded (lost, or received after the AHRS sample)"
            for i in found
        ]
    elif c == 0:
        lines.append(
            "  not explained by one input, from the first command on: were the settings those of the run "
            "(--scenario, --set)?"
        )
    else:
        lines.append(
            "  not explained by leaving out one input of this step: an earlier message the controller "
            "did not get, or other settings (--scenario, --set)"
        )
    return tuple(lines)


def format_rerun(result: RerunResult) -> str:
    """Return the text ``auv-homing rerun`` prints."""
    lines = [
        f"Log:         {result.log}",
        f"Compared:    {result.t_s.shape[0]} wrenches ({result.skipped} logged without a re-run command, "
        f"{result.extra} re-run commands without a logged wrench; not replayable: {result.stalled} zero "
        f"wrenches of the stall watchdog, {result.exit_zero} of the exit)",
        f"Inputs:      pings from {result.tdoa_source}; supervisor clock {result.clock}",
        f"Frames:      {result.convention}; array from {result.array_source}",
        f"Overrides:   {' '.join(result.overrides) or 'none'}",
        f"{'axis':<6} {'max |diff|':>12} {'RMS diff':>12} {'max rel':>10} {'at [s]':>9}  "
        f"diverges (rel > {result.rel_tol:g})",
    ]
    for a in result.axes:
        when = f"from {a.first_divergence_s:.3f} s" if a.first_divergence_s is not None else "never"
        lines.append(
            f"{a.name:<6} {a.max_abs:12.4g} {a.rms:12.4g} {a.max_rel:10.3g} {a.t_max_s:9.3f}  "
            f"{when}  [{a.unit}]"
        )
    lines += list(result.explanation)
    return "\n".join(lines)
