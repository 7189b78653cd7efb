"""Closed-loop simulation: the plant of eq. (10), sampled sensors, the homing law, a fixed-step RK4.

The plant state ``x`` (13,) is ``[p (3, {I} NED, m), q (4, unit quaternion {B}→{I}), v_r (3, body
FRD, m/s, through the water), ω (3, body, rad/s)]``. The current ``v_c_I`` is constant in {I}, so
``ṗ = R v_r + v_c_I`` and the velocity over ground in the body frame is ``v = v_r + Rᵀ v_c_I``.

Sensors are sampled at their own rates (:func:`~.schedule.sensors_due`, the schedule every closed
loop calls) and held (zero-order hold) between samples:

- AHRS (attitude and ω) every ``ahrs_every`` steps; the law is evaluated on every AHRS sample, as the
  controller node does, and its command is held until the next one;
- DVL (``v`` and ``v_r``) every ``dvl_every`` steps;
- USBL every ``ping_every`` steps: spherical-wave arrival times from the true geometry
  (:func:`~auv_homing_ros.core.usbl.arrival_times`, *not* the controller's plane-wave model), plus
  Gaussian timing noise per hydrophone, quantization, and a ping-dropout probability. A dropped ping
  leaves the previous one held. Between pings the law gets the held Δ, or (``between_pings``
  rotate) the last ping's direction rotated by the attitude change since it.

The integrator is classical RK4 with the input held over the step; the quaternion is renormalised
after every step so ``R`` stays a rotation. Random numbers come from numba's generator, seeded per
run from ``scenario.seed``.

A run *arrives* when the USBL array centre (the point the law steers onto the pinger) comes within
the arrival radius of the pinger. It stops there (``stop_at`` :data:`STOP_AT_ARRIVAL`), or goes on
until the range to the pinger grows again (:data:`STOP_AT_OVERFLIGHT`, under a second more), so
that its closest approach is the true miss distance; at the latest it stops at the time limit, or
when the state is no longer finite. :func:`track` is that stop rule and the run's summary row
(:data:`SUMMARY_FIELDS`), shared by the single run and the batch.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
from numba import njit

from auv_homing_ros.core.between_pings import rotated_direction
from auv_homing_ros.core.control import ControlGains, law_of_direction, z1_into
from auv_homing_ros.core.geometry import quat_rate, quat_unit, rot_from_quat, rotation, rpy_from_rot
from auv_homing_ros.core.usbl import (
    UsblModel,
    arrival_fit,
    arrival_times_into,
    direction_of_arrivals,
    tdoa_from_arrivals_into,
    tdoa_from_direction_into,
)
from auv_homing_ros.core.vec import (
    Quat,
    Vec3,
    add,
    div,
    dot,
    mat3,
    mat_t_vec,
    mat_vec,
    norm,
    scale,
    sub,
    vec3,
)
from auv_homing_ros.core.vehicle import VehicleParams, accelerations
from auv_homing_ros.simulation.schedule import SensorSchedule, sensors_due

__all__ = [
    "BETWEEN_PINGS_HOLD",
    "BETWEEN_PINGS_ROTATE",
    "END_ARRIVAL",
    "END_DIVERGED",
    "END_NAMES",
    "END_OVERFLIGHT",
    "END_TIME_LIMIT",
    "FIRST_PASS_HYSTERESIS",
    "FIRST_PASS_NEAR",
    "LOG_FIELDS",
    "STOP_AT_ARRIVAL",
    "STOP_AT_OVERFLIGHT",
    "SUMMARY_FIELDS",
    "Held",
    "SimSettings",
    "SimTruth",
    "advance",
    "finish",
    "first_ping",
    "law_input_z1_into",
    "measure_arrivals_into",
    "measure_tdoa",
    "measure_tdoa_into",
    "new_held",
    "new_summary",
    "note_command",
    "plant_derivative",
    "rk4_step",
    "run_closed_loop",
    "schedule_of",
    "sense_and_control",
    "track",
]


class SimTruth(NamedTuple):
    """The world the simulator knows and the controller does not."""

    pinger: np.ndarray
    """Pinger position in {I} (NED) [m]."""
    v_c_I: np.ndarray
    """Ocean current, constant, in {I} (NED) [m/s]."""
    receivers: np.ndarray
    """(N, 3) true receiver positions, body frame, about the array centre [m]."""
    offset: np.ndarray
    """(3,) array centre relative to the centre of mass, body frame [m]."""
    pairs: np.ndarray
    """(M, 2) receiver pairs in the paper's order."""
    sound_speed: float
    """True speed of sound [m/s]."""


class SimSettings(NamedTuple):
    """Numerical and sensor settings of one run (all times in seconds)."""

    dt: float
    """Integration step [s]."""
    n_steps: int
    """Time limit in steps."""
    ahrs_every: int
    """AHRS period (and control period) in steps."""
    dvl_every: int
    """DVL period in steps."""
    ping_every: int
    """USBL ping period in steps."""
    toa_noise_std: float
    """Per-hydrophone timing noise, standard deviation [s]."""
    toa_quantization: float
    """Timing quantization step [s] (0: none)."""
    ping_dropout: float
    """Probability that a ping is lost [0, 1)."""
    dvl_noise_std: float
    """DVL noise per axis, standard deviation [m/s]."""
    gyro_noise_std: float
    """AHRS rate noise per axis, standard deviation [rad/s]."""
    arrival_radius: float
    """The run arrives when the array centre is this close to the pinger [m]."""
    stop_at: int
    """Where an arrived run stops: :data:`STOP_AT_ARRIVAL` or :data:`STOP_AT_OVERFLIGHT`."""
    success_radius: float
    """A run succeeds when its closest approach is at most this [m]."""
    log_every: int
    """Log decimation in steps."""
    seed: int
    """Seed of the run's random numbers."""
    between_pings: int
    """What the law gets between pings: :data:`BETWEEN_PINGS_HOLD` or :data:`BETWEEN_PINGS_ROTATE`."""


#: An arrived run stops at the first step within the arrival radius.
STOP_AT_ARRIVAL = 0
#: An arrived run goes on until the range grows again: its closest approach is the miss distance.
STOP_AT_OVERFLIGHT = 1

#: Between pings the law gets the last ping's Δ, held (zero-order hold).
BETWEEN_PINGS_HOLD = 0
#: Between pings the law gets Δ_eq = −H_R R_nowᵀ R_ping d_ping / Vp: the last ping's unit direction
#: rotated by the attitude change since that ping (:func:`~.between_pings.rotated_direction`).
BETWEEN_PINGS_ROTATE = 1


class Held(NamedTuple):
    """What a run holds between samples (arrays updated in place by :func:`sense_and_control`)."""

    meas: np.ndarray
    """(9,) the last DVL and AHRS samples: v over ground, v_r through water [m/s], ω [rad/s], body."""
    d_ping: np.ndarray
    """(3,) the last ping's unit direction, body frame at the ping."""
    R_ping: np.ndarray
    """(3, 3) the attitude at the last ping."""
    tau: np.ndarray
    """(3,) the command [N, N·m, N·m], held until the next AHRS sample."""
    aux: np.ndarray
    """(8,) z2, z3 (2), V1, V3 and the direction d = −PΔ (3) of the last law evaluation."""
    d_d: np.ndarray
    """(3,) the desired direction d_d of the last law evaluation, body frame (for its z1)."""
    toa: np.ndarray
    """(N,) scratch: a ping's arrival times [s]."""
    work: np.ndarray
    """(M,) scratch: the law's input Δ_eq of a logged step [s]."""
    fit: np.ndarray
    """(3, N) the ping fit −P Δ as a map of the arrival times (:func:`~.usbl.arrival_fit`) [1/s]."""


#: Columns of the log matrix returned by :func:`run_closed_loop`, in order.
LOG_FIELDS: tuple[str, ...] = (
    "t",
    "x", "y", "z",
    "qw", "qx", "qy", "qz",
    "roll", "pitch", "yaw",
    "u", "v", "w",
    "u_r", "v_r", "w_r",
    "p", "q", "r",
    "tau_u", "tau_q", "tau_r",
    "z2", "z3_q", "z3_r",
    "V1", "V3",
    "range",
    "d_x", "d_y", "d_z",
)  # fmt: skip

#: Columns of a run's summary row (:func:`track`; the batch's ``BatchResult.summary``), in order:
#: ``arrived`` (1.0/0.0) and ``t_arrival`` [s] (NaN if not): first step within the arrival radius;
#: ``cpa`` closest approach of the USBL array centre to the pinger [m] at ``t_cpa`` [s] (with
#: :data:`STOP_AT_OVERFLIGHT`, or a run that never arrives, the true miss distance within the time
#: limit); ``success`` (1.0/0.0) ``cpa`` at most ``success_radius``; ``first_pass`` the closest
#: approach of the first pass (NaN if never within :data:`FIRST_PASS_NEAR`); ``path_length`` of the
#: centre of mass over ground [m]; ``t_end`` the last simulated instant [s]; ``end`` what ended the
#: run (:data:`END_NAMES` index); ``peak_tau_u`` [N],
#: ``peak_tau_q``, ``peak_tau_r`` [N·m] the largest |command| over every evaluation of the law (after
#: saturation); ``peak_rate`` the largest true |q| or |r| [rad/s] (a sampled loop gone unstable
#: shows there first).
SUMMARY_FIELDS: tuple[str, ...] = (
    "arrived", "t_arrival", "cpa", "t_cpa", "success", "first_pass", "path_length", "t_end", "end",
    "peak_tau_u", "peak_tau_q", "peak_tau_r", "peak_rate",
)  # fmt: skip
_ARRIVED, _T_ARR, _CPA, _T_CPA, _SUCCESS, _FIRST, _PATH, _T_END, _END = 0, 1, 2, 3, 4, 5, 6, 7, 8
_PEAK_TAU, _PEAK_RATE = 9, 12

#: What ended a run (column ``end``): :data:`END_NAMES` ``[end]``.
END_TIME_LIMIT, END_ARRIVAL, END_OVERFLIGHT, END_DIVERGED = 0, 1, 2, 3
END_NAMES: tuple[str, ...] = ("time limit", "arrival", "overflight", "diverged")
#: The run goes on (what :func:`track` returns before the end).
_GOING = -1
#: The first pass ends once the range, having come within ``FIRST_PASS_NEAR`` [m] of the pinger,
#: grows ``FIRST_PASS_HYSTERESIS`` [m] beyond its minimum so far.
FIRST_PASS_NEAR = 50.0
FIRST_PASS_HYSTERESIS = 1.0


@njit(cache=True)
def schedule_of(cfg: SimSettings) -> SensorSchedule:
    """The run's sensor schedule (ground truth = the log, every ``log_every`` steps)."""
    return SensorSchedule(cfg.dvl_every, cfg.ping_every, cfg.ahrs_every, cfg.log_every)


State = tuple[Vec3, Quat, Vec3, Vec3]
"""The plant state ``(p, q, v_r, ω)`` as tuples (the array ``x`` of the module docstring)."""


@njit(cache=True, error_model="numpy")
def state_of(x: np.ndarray) -> State:
    """The state array ``x`` (13,) as a :data:`State`."""
    return (x[0], x[1], x[2]), (x[3], x[4], x[5], x[6]), (x[7], x[8], x[9]), (x[10], x[11], x[12])


@njit(cache=True, error_model="numpy")
def state_array(s: State) -> np.ndarray:
    """A :data:`State` as the array ``x`` (13,)."""
    return np.array(s[0] + s[1] + s[2] + s[3])


@njit(cache=True, error_model="numpy", inline="always")
def plant_rates(s: State, tau: Vec3, v_c_I: Vec3, veh: VehicleParams) -> State:
    """ẋ for ``x = (p, q, v_r, ω)``: eq. (1) kinematics with the current, eq. (10) dynamics."""
    _, q, v_r, omega = s
    R = rotation(q)
    v_r_dot, omega_dot = accelerations(v_r, omega, R, tau, veh)
    return add(mat_vec(R, v_r), v_c_I), quat_rate(q, omega), v_r_dot, omega_dot  # ṗ = R v_r + v_c


@njit(cache=True, error_model="numpy")
def _axpy(s: State, h: float, k: State) -> State:
    """The state s + h k, part by part (h a scalar, k a slope)."""
    q, kq = s[1], k[1]
    q_new = (q[0] + h * kq[0], q[1] + h * kq[1], q[2] + h * kq[2], q[3] + h * kq[3])
    return add(s[0], scale(h, k[0])), q_new, add(s[2], scale(h, k[2])), add(s[3], scale(h, k[3]))


@njit(cache=True, error_model="numpy")
def _rk4_slope(k1: State, k2: State, k3: State, k4: State) -> State:
    """k1 + 2 k2 + 2 k3 + k4, part by part: the slope of a classical Runge–Kutta step (times 6)."""
    return _axpy(_axpy(_axpy(k1, 2.0, k2), 2.0, k3), 1.0, k4)


@njit(cache=True, error_model="numpy")
def rk4(s: State, tau: Vec3, dt: float, v_c_I: Vec3, veh: VehicleParams) -> State:
    """One classical Runge–Kutta step of :func:`plant_rates` with ``tau`` held; q renormalised."""
    k1 = plant_rates(s, tau, v_c_I, veh)
    k2 = plant_rates(_axpy(s, 0.5 * dt, k1), tau, v_c_I, veh)
    k3 = plant_rates(_axpy(s, 0.5 * dt, k2), tau, v_c_I, veh)
    k4 = plant_rates(_axpy(s, dt, k3), tau, v_c_I, veh)
    p, q, v_r, omega = _axpy(s, dt / 6.0, _rk4_slope(k1, k2, k3, k4))
    return p, quat_unit(q), v_r, omega


@njit(cache=True, error_model="numpy")
def plant_derivative(x: np.ndarray, tau: np.ndarray, v_c_I: np.ndarray, veh: VehicleParams) -> np.ndarray:
    """:func:`plant_rates` of arrays: ẋ (13,) for ``x = [p, q, v_r, ω]``."""
    return state_array(plant_rates(state_of(x), vec3(tau), vec3(v_c_I), veh))


@njit(cache=True, error_model="numpy")
def rk4_step(x: np.ndarray, tau: np.ndarray, dt: float, v_c_I: np.ndarray, veh: VehicleParams) -> np.ndarray:
    """:func:`rk4` of arrays: the state (13,) one step ``dt`` [s] later, ``tau`` held."""
    return state_array(rk4(state_of(x), vec3(tau), dt, vec3(v_c_I), veh))


@njit(cache=True, error_model="numpy")
def advance(x: np.ndarray, tau: np.ndarray, dt: float, v_c_I: np.ndarray, veh: VehicleParams) -> float:
    """:func:`rk4` of the state array ``x`` (13,) in place; returns the distance travelled by p [m].

    The plant step of every simulation loop (single run and batch).
    """
    s = state_of(x)
    p, q, v_r, omega = rk4(s, vec3(tau), dt, vec3(v_c_I), veh)
    travelled = norm(sub(p, s[0]))
    for a in range(3):
        x[a] = p[a]
        x[7 + a] = v_r[a]
        x[10 + a] = omega[a]
    for a in range(4):
        x[3 + a] = q[a]
    return travelled


@njit(cache=True, error_model="numpy")
def centre_of(s: State, offset: Any) -> Vec3:
    """Position of the USBL array centre in {I} [m]: p + R offset."""
    return add(s[0], mat_vec(rotation(s[1]), vec3(offset)))


@njit(cache=True, error_model="numpy")
def array_centre(x: np.ndarray, offset: np.ndarray) -> np.ndarray:
    """:func:`centre_of` the state array ``x``, as an array."""
    return np.array(centre_of(state_of(x), offset))


@njit(cache=True, error_model="numpy")
def measure_arrivals_into(
    t: np.ndarray, x: np.ndarray, truth: SimTruth, noise_std: float, quantization: float
) -> None:
    """One ping's arrival times into ``t`` (N,) [s]: spherical waves at the true pose, noised, quantized.

    Timing noise (standard deviation ``noise_std`` [s]) and quantization (step ``quantization``
    [s], 0: none) per hydrophone.
    """
    p, q, _, _ = state_of(x)
    arrival_times_into(t, truth.receivers, truth.offset, p, rotation(q), truth.pinger, truth.sound_speed)
    for i in range(t.shape[0]):
        if noise_std > 0.0:
            t[i] = t[i] + noise_std * np.random.standard_normal()
        if quantization > 0.0:
            t[i] = np.round(t[i] / quantization) * quantization


@njit(cache=True, error_model="numpy")
def measure_tdoa_into(
    out: np.ndarray, t: np.ndarray, x: np.ndarray, truth: SimTruth, noise_std: float, quantization: float
) -> None:
    """One ping into ``out`` (M,): Δ [s] of the arrivals ``t`` (N,) of :func:`measure_arrivals_into`."""
    measure_arrivals_into(t, x, truth, noise_std, quantization)
    tdoa_from_arrivals_into(out, t, truth.pairs)


@njit(cache=True, error_model="numpy")
def measure_tdoa(x: np.ndarray, truth: SimTruth, noise_std: float, quantization: float) -> np.ndarray:
    """:func:`measure_tdoa_into` a new array: Δ (M,) [s]."""
    out = np.empty(truth.pairs.shape[0])
    measure_tdoa_into(out, np.empty(truth.receivers.shape[0]), x, truth, noise_std, quantization)
    return out


@njit(cache=True, error_model="numpy")
def new_held(n: int, m: int) -> Held:
    """Zeroed hold buffers for an array of ``n`` receivers and ``m`` TDOA pairs."""
    return Held(
        np.zeros(9), np.zeros(3), np.eye(3), np.zeros(3), np.zeros(8), np.zeros(3), np.zeros(n),
        np.zeros(m), np.zeros((3, n)),
    )  # fmt: skip


@njit(cache=True, error_model="numpy")
def _take_ping(x: np.ndarray, truth: SimTruth, usbl: UsblModel, cfg: SimSettings, held: Held) -> None:
    """Measure a ping at the true pose; keep its unit direction and the attitude.

    The law's input is Δ_eq of the unit least-squares direction d
    (:func:`~auv_homing_ros.core.usbl.plane_wave_into`), as the usbl_driver publishes it; the law
    is handed d itself (:func:`sense_and_control`). The least-squares direction −P Δ comes from the
    arrival times through ``held.fit``. A ping without a direction (d̂ = 0) is dropped, as the ping
    check rejects it.
    """
    measure_arrivals_into(held.toa, x, truth, cfg.toa_noise_std, cfg.toa_quantization)
    d_hat = direction_of_arrivals(held.fit, held.toa)
    if dot(d_hat, d_hat) > 0.0:
        d = div(d_hat, norm(d_hat))  # as plane_wave_into
        for a in range(3):
            held.d_ping[a] = d[a]
        R = rotation(state_of(x)[1])
        for a in range(3):
            for b in range(3):
                held.R_ping[a, b] = R[a][b]


@njit(cache=True, error_model="numpy")
def first_ping(x: np.ndarray, truth: SimTruth, usbl: UsblModel, cfg: SimSettings, held: Held) -> None:
    """Seed the random numbers with ``cfg.seed``, fill ``held.fit``, take the ping at t = 0."""
    np.random.seed(cfg.seed)
    held.fit[:] = arrival_fit(usbl.P, truth.pairs, truth.receivers.shape[0])
    _take_ping(x, truth, usbl, cfg, held)


@njit(cache=True, error_model="numpy")
def sense_and_control(
    k: int,
    x: np.ndarray,
    truth: SimTruth,
    usbl: UsblModel,
    veh: VehicleParams,
    gains: ControlGains,
    cfg: SimSettings,
    held: Held,
) -> bool:
    """Step ``k``'s sensor samples (zero-order hold) and, at AHRS instants, the law; True if it ran.

    The one step body of every simulation loop (single run, batch, between-pings modes): the sensor
    schedule and the order of random draws live here only. Updates ``held`` in place.
    """
    due = sensors_due(k, schedule_of(cfg))
    _, q, v_r_true, omega_true = state_of(x)
    R = rotation(q)
    meas = held.meas
    if due.dvl:
        v_c = mat_t_vec(R, vec3(truth.v_c_I))  # the current in the body frame
        for a in range(3):
            meas[a] = v_r_true[a] + v_c[a]
            meas[3 + a] = v_r_true[a]
        if cfg.dvl_noise_std > 0.0:
            for a in range(3):
                meas[3 + a] += cfg.dvl_noise_std * np.random.standard_normal()
            for a in range(3):
                meas[a] += cfg.dvl_noise_std * np.random.standard_normal()
    if due.ping and (cfg.ping_dropout == 0.0 or np.random.random() >= cfg.ping_dropout):
        _take_ping(x, truth, usbl, cfg, held)
    if not due.ahrs:
        return False
    for a in range(3):
        meas[6 + a] = omega_true[a]
    if cfg.gyro_noise_std > 0.0:
        for a in range(3):
            meas[6 + a] += cfg.gyro_noise_std * np.random.standard_normal()
    # The direction of the law's input Δ_eq (the ping's, or rotated between pings): −P Δ_eq of a
    # unit direction is that direction (P H_R = Vp I), so the law is handed it instead of Δ_eq,
    # which is formed only for the z1 of a logged step (law_input_z1_into).
    if cfg.between_pings == BETWEEN_PINGS_ROTATE:
        d_in = rotated_direction(held.d_ping, held.R_ping, R)
    else:
        d_in = vec3(held.d_ping)
    v, v_r, omega = (meas[0], meas[1], meas[2]), (meas[3], meas[4], meas[5]), (meas[6], meas[7], meas[8])
    tau, z2, z3, V1, V3, _, d, d_d = law_of_direction(d_in, v, v_r, omega, R, veh, gains)
    aux = (z2, z3[0], z3[1], V1, V3, d[0], d[1], d[2])
    for a in range(3):
        held.tau[a] = tau[a]
        held.d_d[a] = d_d[a]
    for a in range(8):
        held.aux[a] = aux[a]
    return True


@njit(cache=True, error_model="numpy")
def law_input_z1_into(z1: np.ndarray, usbl: UsblModel, held: Held) -> None:
    """z1 (M,) [s] of the last law evaluation into ``z1``, from its input direction and d_d.

    The input is Δ_eq = −H_R d / Vp (eq. 4) of the direction d the law was handed, formed in
    ``held.work``: the Δ a node would have been given (:func:`~.core.control.z1_into`).
    """
    d = (held.aux[5], held.aux[6], held.aux[7])
    tdoa_from_direction_into(held.work, usbl.H_R, usbl.Vp, d)
    z1_into(z1, held.work, vec3(held.d_d), usbl)


@njit(cache=True, error_model="numpy")
def new_summary() -> np.ndarray:
    """A run's summary row before its first step (columns :data:`SUMMARY_FIELDS`)."""
    s = np.zeros(len(SUMMARY_FIELDS))
    s[_T_ARR] = np.nan
    s[_CPA] = np.inf
    s[_FIRST] = np.nan
    s[_END] = _GOING
    return s


@njit(cache=True, error_model="numpy")
def note_command(s: np.ndarray, tau: np.ndarray) -> None:
    """Keep the largest |τ| per axis of the law's evaluations in the summary row ``s``."""
    for a in range(3):
        s[_PEAK_TAU + a] = max(s[_PEAK_TAU + a], abs(tau[a]))


@njit(cache=True, error_model="numpy")
def track(s: np.ndarray, k: int, x: np.ndarray, truth: SimTruth, cfg: SimSettings) -> tuple[float, int]:
    """Step ``k``'s range of the array centre to the pinger [m], and whether the run ends here.

    Updates the summary row ``s`` (closest approach, first pass, arrival, peak rate, ``t_end``);
    returns ``(range, end)`` with ``end`` the :data:`END_NAMES` index when the run ends at this step
    (the stop rule of every loop: arrival or the overflight per ``cfg.stop_at``, the time limit, a
    non-finite state), else −1.
    """
    t = k * cfg.dt
    s[_T_END] = t
    rng = norm(sub(vec3(truth.pinger), centre_of(state_of(x), truth.offset)))
    if not np.isfinite(rng) or not np.isfinite(x[11] + x[12]):
        return rng, END_DIVERGED
    s[_PEAK_RATE] = max(s[_PEAK_RATE], abs(x[11]), abs(x[12]))
    if rng < s[_CPA]:
        s[_CPA] = rng
        s[_T_CPA] = t
    elif s[_CPA] < FIRST_PASS_NEAR and np.isnan(s[_FIRST]) and rng > s[_CPA] + FIRST_PASS_HYSTERESIS:
        s[_FIRST] = s[_CPA]
    if s[_ARRIVED] == 0.0 and rng < cfg.arrival_radius:
        s[_ARRIVED] = 1.0
        s[_T_ARR] = t
    if s[_ARRIVED] == 1.0:
        if cfg.stop_at == STOP_AT_ARRIVAL:
            return rng, END_ARRIVAL
        if rng > s[_CPA]:
            return rng, END_OVERFLIGHT
    if k >= cfg.n_steps:
        return rng, END_TIME_LIMIT
    return rng, _GOING


@njit(cache=True, error_model="numpy")
def finish(s: np.ndarray, end: int, cfg: SimSettings) -> None:
    """Close the summary row ``s`` of a run that ended with ``end``: its end and success.

    The first pass of a run that came within :data:`FIRST_PASS_NEAR` but whose range never grew by
    the hysteresis is its closest approach.
    """
    s[_END] = end
    s[_SUCCESS] = 1.0 if s[_CPA] <= cfg.success_radius else 0.0
    if np.isnan(s[_FIRST]) and s[_CPA] < FIRST_PASS_NEAR:
        s[_FIRST] = s[_CPA]


@njit(cache=True, error_model="numpy")
def run_closed_loop(
    x0: np.ndarray,
    truth: SimTruth,
    usbl: UsblModel,
    veh: VehicleParams,
    gains: ControlGains,
    cfg: SimSettings,
) -> tuple[np.ndarray, np.ndarray, int, np.ndarray]:
    """Simulate one homing run from ``x0``.

    Returns ``(log, z1_log, n_logged, summary)``: ``log`` has the columns :data:`LOG_FIELDS` (first
    ``n_logged`` rows valid: every ``log_every`` steps and the last step), ``z1_log`` the matching z1
    rows, ``summary`` the run's row of :data:`SUMMARY_FIELDS`.
    """
    m = truth.pairs.shape[0]
    n_log = cfg.n_steps // cfg.log_every + 2
    # Rows past n_logged are never read; np.empty leaves their pages untouched (z1_log is the larger).
    log = np.empty((n_log, len(LOG_FIELDS)))
    z1_log = np.empty((n_log, m))

    x = x0.copy()
    held = new_held(truth.receivers.shape[0], m)
    first_ping(x, truth, usbl, cfg, held)
    s = new_summary()
    n_logged = 0
    schedule = schedule_of(cfg)
    end = _GOING
    for k in range(cfg.n_steps + 1):
        if sense_and_control(k, x, truth, usbl, veh, gains, cfg, held):
            note_command(s, held.tau)
        rng, end = track(s, k, x, truth, cfg)
        if sensors_due(k, schedule).truth or end != _GOING:
            R_true = rot_from_quat(x[3:7])
            row = log[n_logged]
            row[0] = k * cfg.dt
            row[1:4] = x[0:3]
            row[4:8] = x[3:7]
            row[8:11] = rpy_from_rot(R_true)
            v_c = mat_t_vec(mat3(R_true), vec3(truth.v_c_I))  # the current in the body frame
            for a in range(3):
                row[11 + a] = x[7 + a] + v_c[a]
            row[14:17] = x[7:10]
            row[17:20] = x[10:13]
            row[20:23] = held.tau
            row[23:28] = held.aux[0:5]
            row[28] = rng
            row[29:32] = held.aux[5:8]
            law_input_z1_into(z1_log[n_logged], usbl, held)
            n_logged += 1
        if end != _GOING:
            break
        s[_PATH] += advance(x, held.tau, cfg.dt, truth.v_c_I, veh)
    finish(s, end, cfg)
    return log, z1_log, n_logged, s
