"""Batched closed-loop simulation: many independent homing runs advanced together, step by step.

The state of every run lives in arrays with a leading batch axis ``B``: ``x`` (B, 13) holds
``[p, q, v_r, ω]`` of :mod:`.sim` (positions in {I} NED [m], unit quaternions {B}→{I}, velocities
through the water [m/s] and rates [rad/s] in the body frame), ``R_meas`` (B, 3, 3) the AHRS
rotations, ``v_meas``/``v_r_meas``/``omega_meas`` (B, 3) the held DVL and AHRS samples, ``tdoa``
(B, M) the held USBL TDOAs [s] and ``tau`` (B, 3) the held commands [N, N·m, N·m]. One sweep
advances every active run by ``sweep_steps`` integration steps (1: strict lock-step), so all runs
move through simulated time together and a run that has arrived stops costing anything.

There is ONE implementation of each equation: a run's step calls the same compiled functions as
:func:`~auv_homing_ros.core.sim.run_closed_loop` — :func:`~auv_homing_ros.core.sim.measure_tdoa`
(spherical-wave TOA truth, noise, quantization), :func:`~auv_homing_ros.core.control.homing_law`
(eqs. 6/7 and 11/13), :func:`~auv_homing_ros.core.sim.rk4_step` (eq. 10) and
:func:`~auv_homing_ros.core.sim.array_centre` — with the same sensor schedule and the same order of
random draws, so a run of the batch reproduces the single run with the same seed (a test checks
1e-9 relative; in practice the results are bit-identical).

Random numbers: the single run seeds numba's (thread-local, Mersenne-Twister) ``np.random`` with
``cfg.seed`` and then draws in a fixed order. Here each run owns a copy of that generator state
(``_RNG_STATE_BYTES`` bytes, the ``rnd_state_t`` struct of numba's ``_random.c``), loaded into the
thread's generator before the run's steps and saved after them. Each run therefore sees exactly its
own stream, whatever the batch size, the sweep length or the thread that executes it.

Memory stays bounded: per run a summary row (:data:`SUMMARY_FIELDS`) and a decimated trajectory
(``t, x, y, z`` every ``traj_every`` steps plus the last instant), never every step of every run.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from llvmlite import ir
from numba import njit, prange, types
from numba.core import cgutils
from numba.core.registry import cpu_target
from numba.cpython import randomimpl
from numba.extending import intrinsic
from numba.typed import List

from auv_homing_ros.core.control import ControlGains, homing_law
from auv_homing_ros.core.geometry import matvec, rot_from_quat
from auv_homing_ros.core.scenario import Scenario
from auv_homing_ros.core.sim import (
    SimSettings,
    SimTruth,
    array_centre,
    measure_tdoa,
    rk4_step,
)
from auv_homing_ros.core.usbl import UsblModel
from auv_homing_ros.core.vehicle import VehicleParams

__all__ = [
    "SUMMARY_FIELDS",
    "TRAJ_FIELDS",
    "BatchResult",
    "RunInputs",
    "inputs_of",
    "simulate_batch",
    "simulate_scenarios",
]

#: Columns of :attr:`BatchResult.summary`, one row per run.
#: ``arrived`` (1.0/0.0); ``t_arrival`` [s] (NaN if not arrived); ``cpa`` closest approach of the
#: USBL array centre to the pinger [m] at ``t_cpa`` [s]; ``path_length`` of the centre of mass over
#: ground [m]; ``t_end`` last simulated instant [s]; ``peak_tau_u`` [N], ``peak_tau_q``,
#: ``peak_tau_r`` [N·m]: largest |command| over every evaluation of the law (after saturation).
SUMMARY_FIELDS: tuple[str, ...] = (
    "arrived",
    "t_arrival",
    "cpa",
    "t_cpa",
    "path_length",
    "t_end",
    "peak_tau_u",
    "peak_tau_q",
    "peak_tau_r",
)
_S_ARRIVED, _S_T_ARR, _S_CPA, _S_T_CPA, _S_PATH, _S_T_END, _S_PEAK = 0, 1, 2, 3, 4, 5, 6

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


@njit(cache=True, error_model="numpy")
def _start_run(
    i: int,
    x: np.ndarray,
    tdoa: np.ndarray,
    rng: np.ndarray,
    summary: np.ndarray,
    truth: SimTruth,
    cfg: SimSettings,
) -> None:
    """Seed run ``i``'s generator and take its first ping, as :func:`run_closed_loop` does before its loop."""
    np.random.seed(cfg.seed)
    tdoa[i] = measure_tdoa(x[i], truth, cfg.toa_noise_std, cfg.toa_quantization)
    _rng_save(rng[i])
    summary[i, _S_ARRIVED] = 0.0
    summary[i, _S_T_ARR] = np.nan
    summary[i, _S_CPA] = np.inf
    summary[i, _S_T_CPA] = 0.0
    summary[i, _S_PATH] = 0.0
    summary[i, _S_T_END] = 0.0
    summary[i, _S_PEAK : _S_PEAK + 3] = 0.0


@njit(cache=True, error_model="numpy")
def _advance_run(
    i: int,
    k0: int,
    k1: int,
    x: np.ndarray,
    tau: np.ndarray,
    tdoa: np.ndarray,
    v_meas: np.ndarray,
    v_r_meas: np.ndarray,
    omega_meas: np.ndarray,
    R_meas: np.ndarray,
    rng: np.ndarray,
    summary: np.ndarray,
    traj: np.ndarray,
    n_traj: np.ndarray,
    truth: SimTruth,
    usbl: UsblModel,
    veh: VehicleParams,
    gains: ControlGains,
    cfg: SimSettings,
    traj_every: int,
) -> bool:
    """Advance run ``i`` over steps ``k0 ≤ k < k1``; False once it has arrived or reached its limit.

    The step body is :func:`~auv_homing_ros.core.sim.run_closed_loop`'s, statement for statement
    (sensor schedule, zero-order holds, draw order), with the full log replaced by the summary row
    and the decimated trajectory.
    """
    random = _uses_rng(cfg)
    if random:
        _rng_load(rng[i])
    s = summary[i]
    alive = True
    for k in range(k0, k1):
        t = k * cfg.dt
        xi = x[i]
        R_true = rot_from_quat(xi[3:7])
        # Sensors (zero-order hold between samples).
        if k % cfg.dvl_every == 0:
            v_r_meas[i] = xi[7:10]
            v_meas[i] = xi[7:10] + matvec(R_true.T, truth.v_c_I)
            if cfg.dvl_noise_std > 0.0:
                v_r_meas[i] += cfg.dvl_noise_std * np.random.standard_normal(3)
                v_meas[i] += cfg.dvl_noise_std * np.random.standard_normal(3)
        if (
            k % cfg.ping_every == 0
            and k > 0
            and (cfg.ping_dropout == 0.0 or np.random.random() >= cfg.ping_dropout)
        ):
            tdoa[i] = measure_tdoa(xi, truth, cfg.toa_noise_std, cfg.toa_quantization)
        if k % cfg.ahrs_every == 0:
            R_meas[i] = R_true
            omega_meas[i] = xi[10:13]
            if cfg.gyro_noise_std > 0.0:
                omega_meas[i] += cfg.gyro_noise_std * np.random.standard_normal(3)
            cmd = homing_law(tdoa[i], v_meas[i], v_r_meas[i], omega_meas[i], R_meas[i], usbl, veh, gains)[0]
            if cfg.saturate:
                cmd = np.minimum(np.maximum(cmd, -veh.limits), veh.limits)
            tau[i] = cmd
            for a in range(3):
                s[_S_PEAK + a] = max(s[_S_PEAK + a], abs(cmd[a]))

        centre = array_centre(xi, truth.offset)
        rng_m = np.sqrt(np.sum((truth.pinger - centre) ** 2))
        if rng_m < s[_S_CPA]:
            s[_S_CPA] = rng_m
            s[_S_T_CPA] = t
        if k % traj_every == 0 or rng_m < cfg.arrival_radius or k == cfg.n_steps:
            row = traj[i, n_traj[i]]
            row[0] = t
            row[1:4] = xi[0:3]
            n_traj[i] += 1
        s[_S_T_END] = t
        if rng_m < cfg.arrival_radius:
            s[_S_ARRIVED] = 1.0
            s[_S_T_ARR] = t
            alive = False
            break
        if k == cfg.n_steps:
            alive = False
            break
        x_next = rk4_step(xi, tau[i], cfg.dt, truth.v_c_I, veh)
        s[_S_PATH] += np.sqrt(np.sum((x_next[0:3] - xi[0:3]) ** 2))
        x[i] = x_next
    if random:
        _rng_save(rng[i])
    return alive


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
    b = x0.shape[0]
    m = truths[0].pairs.shape[0]
    x = x0.copy()
    tau = np.zeros((b, 3))
    tdoa = np.zeros((b, m))
    v_meas = np.zeros((b, 3))
    v_r_meas = np.zeros((b, 3))
    omega_meas = np.zeros((b, 3))
    R_meas = np.zeros((b, 3, 3))
    for i in range(b):
        R_meas[i] = np.eye(3)
    rng = np.zeros((b, _RNG_STATE_BYTES), dtype=np.uint8)
    summary = np.empty((b, len(SUMMARY_FIELDS)))
    traj = np.full((b, n_traj_cap, 4), np.nan)
    n_traj = np.zeros(b, dtype=np.int64)
    alive = np.ones(b, dtype=np.bool_)
    k_max = 0
    for i in range(b):
        _start_run(i, x, tdoa, rng, summary, truths[i], cfgs[i])
        k_max = max(k_max, cfgs[i].n_steps + 1)
    for k0 in range(0, k_max, sweep_steps):
        k1 = min(k0 + sweep_steps, k_max)
        n_alive = 0
        for i in range(b):
            if alive[i]:
                alive[i] = _advance_run(
                    i, k0, k1, x, tau, tdoa, v_meas, v_r_meas, omega_meas, R_meas, rng, summary, traj, n_traj,
                    truths[i], usbls[i], vehicles[i], gains[i], cfgs[i], traj_every[i],
                )  # fmt: skip
                n_alive += alive[i]
        if n_alive == 0:
            break
    return summary, traj, n_traj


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
    b = x0.shape[0]
    m = truths[0].pairs.shape[0]
    x = x0.copy()
    tau = np.zeros((b, 3))
    tdoa = np.zeros((b, m))
    v_meas = np.zeros((b, 3))
    v_r_meas = np.zeros((b, 3))
    omega_meas = np.zeros((b, 3))
    R_meas = np.zeros((b, 3, 3))
    for i in range(b):
        R_meas[i] = np.eye(3)
    rng = np.zeros((b, _RNG_STATE_BYTES), dtype=np.uint8)
    summary = np.empty((b, len(SUMMARY_FIELDS)))
    traj = np.full((b, n_traj_cap, 4), np.nan)
    n_traj = np.zeros(b, dtype=np.int64)
    alive = np.ones(b, dtype=np.bool_)
    k_max = 0
    for i in range(b):
        _start_run(i, x, tdoa, rng, summary, truths[i], cfgs[i])
        k_max = max(k_max, cfgs[i].n_steps + 1)
    for k0 in range(0, k_max, sweep_steps):
        k1 = min(k0 + sweep_steps, k_max)
        n_alive = 0
        for j in prange(b):
            r: Any = np.int64(j)
            if alive[r]:
                alive[r] = _advance_run(
                    r, k0, k1, x, tau, tdoa, v_meas, v_r_meas, omega_meas, R_meas, rng, summary, traj, n_traj,
                    truths[r], usbls[r], vehicles[r], gains[r], cfgs[r], traj_every[r],
                )  # fmt: skip
                n_alive += 1 if alive[r] else 0
        if n_alive == 0:
            break
    return summary, traj, n_traj


# ---------------------------------------------------------------------------------------------
# Python API.
# ---------------------------------------------------------------------------------------------
def _f64(a: Any) -> np.ndarray:
    """A fresh, writable, C-contiguous float64 copy (one numba type for every run of a batch)."""
    return np.ascontiguousarray(np.array(a, dtype=np.float64, copy=True))


@dataclass(frozen=True)
class RunInputs:
    """Everything the compiled loop needs for one run (see :mod:`.sim` and :mod:`.control`)."""

    x0: np.ndarray
    """(13,) initial state ``[p, q, v_r, ω]``."""
    truth: SimTruth
    usbl: UsblModel
    vehicle: VehicleParams
    gains: ControlGains
    cfg: SimSettings

    def normalised(self) -> RunInputs:
        """The same inputs with every array float64/int64, writable and contiguous, every scalar typed."""
        t, u, v, g, c = self.truth, self.usbl, self.vehicle, self.gains, self.cfg
        return RunInputs(
            x0=_f64(self.x0),
            truth=SimTruth(
                pinger=_f64(t.pinger),
                v_c_I=_f64(t.v_c_I),
                receivers=_f64(t.receivers),
                offset=_f64(t.offset),
                pairs=np.ascontiguousarray(np.array(t.pairs, dtype=np.int64, copy=True)),
                sound_speed=float(t.sound_speed),
            ),
            usbl=UsblModel(H_R=_f64(u.H_R), P=_f64(u.P), Vp=float(u.Vp)),
            vehicle=VehicleParams(
                M=_f64(v.M),
                J=_f64(v.J),
                D_lin=_f64(v.D_lin),
                D_quad=_f64(v.D_quad),
                Dw_lin=_f64(v.Dw_lin),
                Dw_quad=_f64(v.Dw_quad),
                r_B=_f64(v.r_B),
                W=float(v.W),
                B=float(v.B),
                limits=_f64(v.limits),
            ),
            gains=ControlGains(
                Vd=float(g.Vd), K1=_f64(g.K1), k2=float(g.k2), K3=_f64(g.K3), use_current=bool(g.use_current)
            ),
            cfg=SimSettings(
                dt=float(c.dt),
                n_steps=int(c.n_steps),
                ahrs_every=int(c.ahrs_every),
                dvl_every=int(c.dvl_every),
                ping_every=int(c.ping_every),
                toa_noise_std=float(c.toa_noise_std),
                toa_quantization=float(c.toa_quantization),
                ping_dropout=float(c.ping_dropout),
                dvl_noise_std=float(c.dvl_noise_std),
                gyro_noise_std=float(c.gyro_noise_std),
                arrival_radius=float(c.arrival_radius),
                log_every=int(c.log_every),
                saturate=bool(c.saturate),
                seed=int(c.seed),
            ),
        )


def inputs_of(scn: Scenario) -> RunInputs:
    """The compiled loop's inputs for a scenario (as :func:`~.run.simulate` builds them)."""
    from auv_homing_ros.core.run import initial_state, settings_of, truth_of

    return RunInputs(
        initial_state(scn), truth_of(scn), scn.array.model, scn.vehicle, scn.gains, settings_of(scn)
    )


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
