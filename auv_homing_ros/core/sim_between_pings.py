"""Closed loop with sparse pings: zero-order hold vs rotation between pings (issue 5, item 3).

A variant of :func:`auv_homing_ros.core.sim.run_closed_loop` that reuses its compiled pieces
(:func:`~auv_homing_ros.core.sim.rk4_step`, :func:`~auv_homing_ros.core.sim.measure_tdoa`,
:func:`~auv_homing_ros.core.control.homing_law`, :func:`~auv_homing_ros.core.sim.array_centre`) and
differs only in what the law is fed between pings:

- ``MODE_HOLD`` (0): the last ping's Δ, held (what ``run_closed_loop`` does);
- ``MODE_ROTATE`` (1): at each ping the least-squares direction ``d̂ = −H_Q⁻¹ H_Rᵀ Δ`` is normalised
  and stored with the attitude ``R_ping``; at each control step the law gets
  ``Δ_eq = −H_R R_nowᵀ R_ping d / Vp`` (:func:`~auv_homing_ros.core.between_pings.rotated_tdoa`).

Sensors, ordering, random draws and the arrival test are those of ``run_closed_loop`` (so
``MODE_HOLD`` reproduces it; a test checks that). The attitude used at a ping is the true one at the
ping instant (the simulated AHRS is noise-free in attitude).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from auv_homing_ros.core.between_pings import rotated_tdoa
from auv_homing_ros.core.control import ControlGains, homing_law
from auv_homing_ros.core.geometry import matvec, rot_from_quat, rpy_from_rot
from auv_homing_ros.core.sim import SimSettings, SimTruth, array_centre, measure_tdoa, rk4_step
from auv_homing_ros.core.usbl import UsblModel, direction_from_tdoa
from auv_homing_ros.core.vehicle import VehicleParams

__all__ = ["BP_LOG_FIELDS", "MODE_HOLD", "MODE_ROTATE", "run_between_pings"]

#: Feed the law the last ping's Δ between pings (zero-order hold).
MODE_HOLD = 0
#: Feed the law the TDOA-equivalent of the last ping's direction rotated by the attitude change.
MODE_ROTATE = 1

#: Columns of the log of :func:`run_between_pings`.
BP_LOG_FIELDS: tuple[str, ...] = (
    "t", "x", "y", "z", "roll", "pitch", "yaw", "range", "tau_u", "tau_q", "tau_r",
)  # fmt: skip


# Not cached on purpose: numba's cache does not notice edits of the core functions this loop calls
# (other files), so a cached copy could silently run stale core code. Compiling costs a few seconds.
@njit(cache=False, error_model="numpy")
def run_between_pings(
    x0: np.ndarray,
    truth: SimTruth,
    usbl: UsblModel,
    veh: VehicleParams,
    gains: ControlGains,
    cfg: SimSettings,
    mode: int,
) -> tuple[np.ndarray, int, bool, float, float, float]:
    """Simulate one run with the between-pings ``mode`` (:data:`MODE_HOLD` or :data:`MODE_ROTATE`).

    Returns ``(log, n_logged, arrived, t_arrival, cpa, path)``.
    ``log`` rows follow :data:`BP_LOG_FIELDS` (t [s], position NED [m], roll/pitch/yaw [rad], range of
    the array centre [m], τ [N, N·m]), first ``n_logged`` valid; ``cpa`` the closest approach [m];
    ``path`` the path length of the centre of mass over ground [m]; ``t_arrival`` NaN if not arrived.
    """
    np.random.seed(cfg.seed)
    n_log = cfg.n_steps // cfg.log_every + 2
    log = np.full((n_log, len(BP_LOG_FIELDS)), np.nan)

    x = x0.copy()
    tau = np.zeros(3)
    tdoa = measure_tdoa(x, truth, cfg.toa_noise_std, cfg.toa_quantization)
    d_ping = direction_from_tdoa(usbl.P, tdoa)
    d_ping = d_ping / np.sqrt(np.sum(d_ping * d_ping))
    R_ping = rot_from_quat(x[3:7])
    v_meas = np.zeros(3)
    v_r_meas = np.zeros(3)
    omega_meas = np.zeros(3)

    cpa = np.inf
    t_arrival = np.nan
    arrived = False
    path = 0.0
    n_logged = 0
    for k in range(cfg.n_steps + 1):
        t = k * cfg.dt
        R_true = rot_from_quat(x[3:7])
        if k % cfg.dvl_every == 0:
            v_r_meas = x[7:10].copy()
            v_meas = x[7:10] + matvec(R_true.T, truth.v_c_I)
            if cfg.dvl_noise_std > 0.0:
                v_r_meas += cfg.dvl_noise_std * np.random.standard_normal(3)
                v_meas += cfg.dvl_noise_std * np.random.standard_normal(3)
        if (
            k % cfg.ping_every == 0
            and k > 0
            and (cfg.ping_dropout == 0.0 or np.random.random() >= cfg.ping_dropout)
        ):
            tdoa = measure_tdoa(x, truth, cfg.toa_noise_std, cfg.toa_quantization)
            d_hat = direction_from_tdoa(usbl.P, tdoa)
            nrm = np.sqrt(np.sum(d_hat * d_hat))
            if nrm > 0.0:
                d_ping = d_hat / nrm
                R_ping = R_true
        if k % cfg.ahrs_every == 0:
            omega_meas = x[10:13].copy()
            if cfg.gyro_noise_std > 0.0:
                omega_meas += cfg.gyro_noise_std * np.random.standard_normal(3)
            law_tdoa = tdoa if mode == MODE_HOLD else rotated_tdoa(d_ping, R_ping, R_true, usbl.H_R, usbl.Vp)
            tau = homing_law(law_tdoa, v_meas, v_r_meas, omega_meas, R_true, usbl, veh, gains)[0]
            if cfg.saturate:
                tau = np.minimum(np.maximum(tau, -veh.limits), veh.limits)

        centre = array_centre(x, truth.offset)
        rng = np.sqrt(np.sum((truth.pinger - centre) ** 2))
        cpa = min(cpa, rng)
        if k % cfg.log_every == 0 or rng < cfg.arrival_radius or k == cfg.n_steps:
            row = log[n_logged]
            row[0] = t
            row[1:4] = x[0:3]
            row[4:7] = rpy_from_rot(R_true)
            row[7] = rng
            row[8:11] = tau
            n_logged += 1
        if rng < cfg.arrival_radius:
            arrived = True
            t_arrival = t
            break
        if k == cfg.n_steps:
            break
        x_next = rk4_step(x, tau, cfg.dt, truth.v_c_I, veh)
        path += np.sqrt(np.sum((x_next[0:3] - x[0:3]) ** 2))
        x = x_next
    return log, n_logged, arrived, t_arrival, cpa, path
