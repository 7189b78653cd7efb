"""Batched closed-loop simulation: many independent homing runs advanced together, step by step.

The state of every run lives in arrays with a leading batch axis ``B``: ``x`` (B, 13) holds
``[p, q, v_r, ω]`` of :mod:`.sim` (positions in {I} NED [m], unit quaternions {B}→{I}, velocities
through the water [m/s] and rates [rad/s] in the body frame), ``R_meas`` (B, 3, 3) the AHRS
rotations, ``v_meas``/``v_r_meas``/``omega_meas`` (B, 3) the held DVL and AHRS samples, ``tdoa``
(B, M) the held USBL TDOAs [s] and ``tau`` (B, 3) the held commands [N, N·m, N·m]. One sweep
advances every active run by ``sweep_steps`` integration steps (1: strict lock-step), so all runs
move through simulated time together and a run that has arrived stops costing anything.

There is ONE implementation of each equation and of the step: a run's step is the same compiled
:func:`~.closed_loop.sense_and_control` (sensor schedule, holds, order of random draws,
the law of eqs. 6/7 and 11/13) and :func:`~.closed_loop.advance` (eq. 10, RK4) that
:func:`~.closed_loop.run_closed_loop` uses, so a run of the batch reproduces the single
run with the same seed (a test checks 1e-9 relative; in practice the results are bit-identical).

Random numbers: the single run seeds numba's (thread-local, Mersenne-Twister) ``np.random`` with
``cfg.seed`` and then draws in a fixed order. Here each run owns a copy of that generator state
(``_RNG_STATE_BYTES`` bytes, the ``rnd_state_t`` struct of numba's ``_random.c``), loaded into the
thread's generator before the run's steps and saved after them. Each run therefore sees exactly its
own stream, whatever the batch size, the sweep length or the thread that executes it.

Memory stays bounded: per run a summary row (:data:`SUMMARY_FIELDS`, the single run's, kept by the
same :func:`~.closed_loop.track`) and a decimated trajectory (``t, x, y, z`` every ``traj_every``
steps plus the last instant), never every step of every run.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
from llvmlite import ir
from numba import njit, prange, types
from numba.core import cgutils
from numba.core.registry import cpu_target
from numba.cpython import randomimpl
from numba.extending import intrinsic
from numba.typed import List

from auv_homing_ros.core.control import ControlGains
from auv_homing_ros.core.usbl import UsblModel
from auv_homing_ros.core.vehicle import VehicleParams
from auv_homing_ros.settings.scenario import Scenario
from auv_homing_ros.simulation.closed_loop import (
    SUMMARY_FIELDS,
    Held,
    SimSettings,
    SimTruth,
    advance,
    finish,
    first_ping,
    new_summary,
    note_command,
    sense_and_control,
    track,
)
from auv_homing_ros.simulation.run import RunInputs, inputs_of

__all__ = [
    "SUMMARY_FIELDS",
    "TRAJ_FIELDS",
    "BatchResult",
    "RunInputs",
    "inputs_of",
    "simulate_batch",
    "simulate_scenarios",
]

_S_PATH = SUMMARY_FIELDS.index("path_length")

#: Columns of :attr:`BatchResult.traj`: time [s] and the centre-of-mass position in {I} NED [m].
TRAJ_FIELDS: tuple[str, ...] = ("t", "x", "y", "z")


# ---------------------------------------------------------------------------------------------
# Per-run generator state: copy numba's thread-local np.random state to and from a byte buffer.
# ---------------------------------------------------------------------------------------------
def _state_size(context: Any) -> int:
    """Size of numba's ``rnd_state_t`` on this target, padding included [bytes]."""
    return int(context.get_abi_sizeof(randomimpl.rnd_state_t))


_RNG_STATE_BYTES = _state_size(cpu_target.target_context)


def _rng_save_typer(typingctx: Any, buf: Any) -> Any:
    """Copy the calling thread's ``np.random`` state into ``buf`` (uint8 array, ``_RNG_STATE_BYTES``)."""
    sig = types.void(buf)

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> None:
        arr = context.make_array(signature.args[0])(context, builder, args[0])
        state = randomimpl.get_state_ptr(context, builder, "np")
        size = ir.Constant(ir.IntType(64), _state_size(context))
        dst = builder.bitcast(arr.data, cgutils.voidptr_t)
        cgutils.raw_memcpy(builder, dst, builder.bitcast(state, cgutils.voidptr_t), size, 1)

    return sig, codegen


def _rng_load_typer(typingctx: Any, buf: Any) -> Any:
    """Make ``buf`` (saved by :func:`_rng_save`) the calling thread's ``np.random`` state."""
    sig = types.void(buf)

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> None:
        arr = context.make_array(signature.args[0])(context, builder, args[0])
        state = randomimpl.get_state_ptr(context, builder, "np")
        size = ir.Constant(ir.IntType(64), _state_size(context))
        src = builder.bitcast(arr.data, cgutils.voidptr_t)
        cgutils.raw_memcpy(builder, builder.bitcast(state, cgutils.voidptr_t), src, size, 1)

    return sig, codegen


#: ``_rng_save(buf)`` / ``_rng_load(buf)``, callable from compiled code only.
_rng_save: Any = intrinsic(_rng_save_typer)
_rng_load: Any = intrinsic(_rng_load_typer)


@njit(cache=True)
def _rng_state_size_ok(buf: np.ndarray) -> bool:
    """Round-trip check of the state copy (used once by :func:`simulate_batch`)."""
    np.random.seed(12345)
    _rng_save(buf)
    a = np.random.standard_normal()
    b = np.random.random()
    _rng_load(buf)
    return np.random.standard_normal() == a and np.random.random() == b


# ---------------------------------------------------------------------------------------------
# The compiled kernel.
# ---------------------------------------------------------------------------------------------
@njit(cache=True, error_model="numpy")
def _uses_rng(cfg: SimSettings) -> bool:
    """Whether a run draws random numbers at all (noise or dropouts)."""
    return (
        cfg.toa_noise_std > 0.0
        or cfg.dvl_noise_std > 0.0
        or cfg.gyro_noise_std > 0.0
        or cfg.ping_dropout > 0.0
    )


class BatchBuffers(NamedTuple):
    """Every run's state and holds, with a leading batch axis (B)."""

    x: np.ndarray  # (B, 13) plant state [p, q, v_r, ω]
    meas: np.ndarray  # (B, 9)  \
    d_ping: np.ndarray  # (B, 3)  | per run, the fields of sim.Held
    R_ping: np.ndarray  # (B, 3, 3)|
    tau: np.ndarray  # (B, 3)    |
    aux: np.ndarray  # (B, 8)    |
    d_d: np.ndarray  # (B, 3)    |
    toa: np.ndarray  # (B, N)    | scratch
    work: np.ndarray  # (B, M)   | scratch
    fit: np.ndarray  # (B, 3, N) /
    rng: np.ndarray  # (B, _RNG_STATE_BYTES) each run's generator state
    summary: np.ndarray  # (B, len(SUMMARY_FIELDS))
    traj: np.ndarray  # (B, cap, 4) decimated t, x, y, z
    n_traj: np.ndarray  # (B,) rows of traj in use


@njit(cache=True, error_model="numpy")
def _allocate(x0: np.ndarray, n: int, m: int, n_traj_cap: int) -> BatchBuffers:
    b = x0.shape[0]
    R_ping = np.zeros((b, 3, 3))
    for i in range(b):
        R_ping[i] = np.eye(3)
    return BatchBuffers(
        x0.copy(),
        np.zeros((b, 9)),
        np.zeros((b, 3)),
        R_ping,
        np.zeros((b, 3)),
        np.zeros((b, 8)),
        np.zeros((b, 3)),
        np.zeros((b, n)),
        np.zeros((b, m)),
        np.zeros((b, 3, n)),
        np.zeros((b, _RNG_STATE_BYTES), dtype=np.uint8),
        np.empty((b, len(SUMMARY_FIELDS))),
        np.full((b, n_traj_cap, 4), np.nan),
        np.zeros(b, dtype=np.int64),
    )


@njit(cache=True, error_model="numpy")
def _unpack(buf: BatchBuffers) -> tuple[np.ndarray, ...]:
    """The fields of ``buf`` as a plain tuple (see :func:`_advance_run`)."""
    return (
        buf.x, buf.meas, buf.d_ping, buf.R_ping, buf.tau, buf.aux, buf.d_d, buf.toa, buf.work, buf.fit,
        buf.rng, buf.summary, buf.traj, buf.n_traj,
    )  # fmt: skip


@njit(cache=True, error_model="numpy")
def _held(buf: BatchBuffers, i: int) -> Held:
    """Run ``i``'s holds as the :class:`~.closed_loop.Held` the shared step updates (views)."""
    return Held(
        buf.meas[i], buf.d_ping[i], buf.R_ping[i], buf.tau[i], buf.aux[i], buf.d_d[i], buf.toa[i],
        buf.work[i], buf.fit[i],
    )  # fmt: skip


@njit(cache=True, error_model="numpy")
def _start_run(i: int, buf: BatchBuffers, truth: SimTruth, usbl: UsblModel, cfg: SimSettings) -> None:
    """Seed run ``i``'s generator and take its first ping, as :func:`run_closed_loop` does before its loop."""
    first_ping(buf.x[i], truth, usbl, cfg, _held(buf, i))
    _rng_save(buf.rng[i])
    buf.summary[i] = new_summary()


@njit(cache=True, error_model="numpy")
def _advance_run(
    i: int,
    k0: int,
    k1: int,
    arrays: tuple[np.ndarray, ...],
    truth: SimTruth,
    usbl: UsblModel,
    veh: VehicleParams,
    gains: ControlGains,
    cfg: SimSettings,
    traj_every: int,
) -> bool:
    """Advance run ``i`` over steps ``k0 ≤ k < k1``; False once it has ended.

    Each step is :func:`~.closed_loop.sense_and_control` (the shared sensor schedule, holds,
    draw order and law), :func:`~.closed_loop.track` (the stop rule and the summary row) then
    :func:`~.closed_loop.advance` (eq. 10, RK4), as in :func:`~.closed_loop.run_closed_loop`; the full log is
    replaced by the decimated trajectory. ``arrays`` are the fields of :class:`BatchBuffers`, passed
    as a plain tuple (numba's parallel lowering cannot pass a named tuple into a ``prange`` body).
    """
    buf = BatchBuffers(*arrays)
    random = _uses_rng(cfg)
    if random:
        _rng_load(buf.rng[i])
    held = _held(buf, i)
    s = buf.summary[i]
    alive = True
    for k in range(k0, k1):
        xi = buf.x[i]
        if sense_and_control(k, xi, truth, usbl, veh, gains, cfg, held):
            note_command(s, held.tau)
        _, end = track(s, k, xi, truth, cfg)
        if k % traj_every == 0 or end >= 0:
            row = buf.traj[i, buf.n_traj[i]]
            row[0] = k * cfg.dt
            row[1:4] = xi[0:3]
            buf.n_traj[i] += 1
        if end >= 0:
            finish(s, end, cfg)
            alive = False
            break
        s[_S_PATH] += advance(xi, held.tau, cfg.dt, truth.v_c_I, veh)
    if random:
        _rng_save(buf.rng[i])
    return alive


@njit(cache=True, error_model="numpy")
def _start_all(buf: BatchBuffers, truths: Any, usbls: Any, cfgs: Any) -> int:
    """Start every run; return the longest run's step count (+1)."""
    k_max = 0
    for i in range(buf.x.shape[0]):
        _start_run(i, buf, truths[i], usbls[i], cfgs[i])
        k_max = max(k_max, cfgs[i].n_steps + 1)
    return k_max


@njit(cache=True, error_model="numpy", nogil=True)
def _run_batch_serial(
    x0: Any,
    truths: Any,
    usbls: Any,
    vehicles: Any,
    gains: Any,
    cfgs: Any,
    traj_every: np.ndarray,
    n_traj_cap: int,
    sweep_steps: int,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """All runs of the batch, one sweep of ``sweep_steps`` steps at a time, runs in order."""
    buf = _allocate(x0, truths[0].receivers.shape[0], truths[0].pairs.shape[0], n_traj_cap)
    k_max = _start_all(buf, truths, usbls, cfgs)
    arrays = _unpack(buf)
    alive = np.ones(x0.shape[0], dtype=np.bool_)
    for k0 in range(0, k_max, sweep_steps):
        for i in range(x0.shape[0]):
            if alive[i]:
                alive[i] = _advance_run(
                    i, k0, min(k0 + sweep_steps, k_max), arrays,
                    truths[i], usbls[i], vehicles[i], gains[i], cfgs[i], traj_every[i],
                )  # fmt: skip
        if not alive.any():
            break
    return buf.summary, buf.traj, buf.n_traj


@njit(cache=True, error_model="numpy", parallel=True)
def _run_batch_parallel(
    x0: Any,
    truths: Any,
    usbls: Any,
    vehicles: Any,
    gains: Any,
    cfgs: Any,
    traj_every: np.ndarray,
    n_traj_cap: int,
    sweep_steps: int,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """As :func:`_run_batch_serial`, the runs of each sweep spread over numba's threads (``prange``)."""
    buf = _allocate(x0, truths[0].receivers.shape[0], truths[0].pairs.shape[0], n_traj_cap)
    k_max = _start_all(buf, truths, usbls, cfgs)
    arrays = _unpack(buf)
    alive = np.ones(x0.shape[0], dtype=np.bool_)
    for k0 in range(0, k_max, sweep_steps):
        for j in prange(x0.shape[0]):
            r: Any = np.int64(j)
            if alive[r]:
                alive[r] = _advance_run(
                    r, k0, min(k0 + sweep_steps, k_max), arrays,
                    truths[r], usbls[r], vehicles[r], gains[r], cfgs[r], traj_every[r],
                )  # fmt: skip
        if not alive.any():
            break
    return buf.summary, buf.traj, buf.n_traj


# ---------------------------------------------------------------------------------------------
# Python API.
# ---------------------------------------------------------------------------------------------
@dataclass
class BatchResult:
    """Summaries and decimated trajectories of a batch of runs (run order as given)."""

    summary: np.ndarray
    """(B, len(SUMMARY_FIELDS)) one row per run, columns :data:`SUMMARY_FIELDS`."""
    traj: np.ndarray
    """(B, T, 4) decimated trajectories, columns :data:`TRAJ_FIELDS`; rows past ``n_traj[i]`` are NaN."""
    n_traj: np.ndarray
    """(B,) valid rows of each trajectory."""
    straight_distance: np.ndarray
    """(B,) distance from the start position (centre of mass) to the pinger [m]."""

    def column(self, name: str) -> np.ndarray:
        """One summary column for every run, (B,)."""
        return self.summary[:, SUMMARY_FIELDS.index(name)]

    def trajectory(self, i: int) -> np.ndarray:
        """Run ``i``'s valid trajectory rows, (n, 4): ``t, x, y, z``."""
        return self.traj[i, : int(self.n_traj[i])]


_RNG_CHECKED: list[bool] = []


def simulate_batch(
    runs: Sequence[RunInputs],
    traj_period: float = 1.0,
    sweep_steps: int | None = None,
    parallel: bool = False,
) -> BatchResult:
    """Simulate independent runs together; each gives what :func:`~.sim.run_closed_loop` gives alone.

    ``traj_period`` [s]: trajectory decimation (rounded to whole steps of each run's ``dt``).
    ``sweep_steps``: steps each run advances per sweep over the batch (1: lock-step; the results do
    not depend on it; default 100, or 2000 with ``parallel`` so that few thread launches are paid).
    ``parallel``: spread the runs of a sweep over numba's threads (``prange``); leave it False
    inside worker processes that already use every core.
    All runs must share one receiver layout (the same number of TDOA pairs M).
    """
    if not runs:
        raise ValueError("simulate_batch: no runs")
    if sweep_steps is None:
        sweep_steps = 2000 if parallel else 100
    if sweep_steps < 1:
        raise ValueError("simulate_batch: sweep_steps must be >= 1")
    norm = [r.normalised() for r in runs]
    m = norm[0].truth.pairs.shape[0]
    if any(r.truth.pairs.shape[0] != m for r in norm):
        raise ValueError("simulate_batch: every run of a batch must use the same receiver layout (same M)")
    if not _RNG_CHECKED:
        if not _rng_state_size_ok(np.zeros(_RNG_STATE_BYTES, dtype=np.uint8)):
            raise RuntimeError("numba's random-state layout is not the one batch.py copies")
        _RNG_CHECKED.append(True)
    every = np.array([max(1, round(traj_period / r.cfg.dt)) for r in norm], dtype=np.int64)
    cap = int(max(r.cfg.n_steps // e + 2 for r, e in zip(norm, every, strict=True)))
    x0 = np.stack([r.x0 for r in norm])
    truths, usbls, vehicles, gains, cfgs = List(), List(), List(), List(), List()
    for r in norm:
        truths.append(r.truth)
        usbls.append(r.usbl)
        vehicles.append(r.vehicle)
        gains.append(r.gains)
        cfgs.append(r.cfg)
    kernel = _run_batch_parallel if parallel else _run_batch_serial
    summary, traj, n_traj = kernel(x0, truths, usbls, vehicles, gains, cfgs, every, cap, int(sweep_steps))
    straight = np.array([np.linalg.norm(r.truth.pinger - r.x0[0:3]) for r in norm])
    return BatchResult(summary=summary, traj=traj, n_traj=n_traj, straight_distance=straight)


def simulate_scenarios(
    scenarios: Sequence[Scenario],
    traj_period: float = 1.0,
    sweep_steps: int | None = None,
    parallel: bool = False,
) -> BatchResult:
    """:func:`simulate_batch` of validated scenarios (one run each, its own ``scenario.seed``)."""
    return simulate_batch([inputs_of(s) for s in scenarios], traj_period, sweep_steps, parallel)
