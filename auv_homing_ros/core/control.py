"""The homing guidance and control law: Section IV (eqs. 6, 7) and Section V (eqs. 11, 13).

Symbols, and the two points the paper leaves implicit (S(v_r) M v_r in eq. 13, ω̇_d for
Section V), in ``docs/paper-to-code.md``. Beyond the paper, off by default:
``heave_compensation`` (:func:`compensated_direction`, derivation in its docstring).

The law's input Δ, on every path (the core simulation and its batch, the supervised run, the
controller node in SIL and on a vehicle), is the plane wave of a **unit** direction:
``Δ_eq = −H_R d / Vp`` with ``d = d̂/‖d̂‖`` the normalised least-squares fit of the ping
(:func:`~auv_homing_ros.core.usbl.plane_wave_tdoa`; the usbl_driver publishes it as ``usbl/tdoa``),
so that the law's ``d = −H_Q⁻¹ H_Rᵀ Δ`` has ‖d‖ = 1. Why the unit d and not the raw fit: V1 =
½‖d − d_d‖² compares d with the unit d_d, and ḋ = −S(ω) d (eq. 4 at a source at infinity) keeps
‖d‖ = 1; the norm of a least-squares fit carries no direction, only the model's error (a spherical
wave across the array: ‖d̂‖ − 1 ≈ +1e-3 at 100 m, +1e-2 at 10 m, +8e-2 at 1 m on the array axis)
and the timing noise; and a USBL that reports bearings gives a unit d.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
from numba import njit

from auv_homing_ros.core.usbl import UsblModel, direction_of, tdoa_from_direction_into
from auv_homing_ros.core.vec import (
    Mat3,
    Vec3,
    add,
    cross,
    diag_solve,
    div,
    dot,
    fma,
    mat3,
    mul,
    neg,
    norm,
    scale,
    sub,
    vec3,
)
from auv_homing_ros.core.vehicle import (
    VehicleParams,
    accelerations,
    drag,
    hydrostatic_force,
    hydrostatic_moment,
)

__all__ = [
    "ControlGains",
    "ControlOutput",
    "HomingController",
    "LawTerms",
    "compensated_direction",
    "compensation",
    "desired_direction",
    "homing_law",
    "law",
    "law_name",
    "law_of_direction",
    "omega_c",
    "omega_d_dot",
    "omega_d_rate",
    "water_acceleration",
    "water_rate",
    "z1_into",
]

_E1 = (1.0, 0.0, 0.0)


class ControlGains(NamedTuple):
    """Settings of the law: the registry's group ``law`` (``settings/catalogue_controller.py``)."""

    desired_speed: float
    """V_d, desired surge speed through the water [m/s] (> 0)."""
    K1: np.ndarray
    """diag{0, k12, k13} as 3 numbers (k11 is unused by the law: S(e1) zeroes it) [1/s]."""
    k2: float
    """k2 > 0, surge error gain [1/s]."""
    K3: np.ndarray
    """diag{k31, k32} > 0 as 2 numbers, angular-rate error gain [1/s]."""
    use_current: bool
    """True: Section V law with v_c = v − v_r. False: Section IV law, current ignored (baseline)."""
    saturate: bool = False
    """Clip τ to the vehicle's actuator limits (the paper assumes none)."""
    heave_compensation: bool = False
    """Beyond the paper. False: the paper's law exactly. True: d_d from v_R' = [V_d, v_r,y, v_r,z]ᵀ,
    so the velocity over ground points at the pinger with a steady sway or heave through the water
    (a vehicle that is not neutrally buoyant); see :func:`compensated_direction`."""


def law_name(gains: ControlGains) -> str:
    """The law ``gains`` select, in words (summaries, diagnostics)."""
    name = "Section V (eqs. 11, 13)" if gains.use_current else "Section IV (eqs. 6, 7), current ignored"
    return name + (", heave compensation (beyond the paper)" if gains.heave_compensation else "")


class ControlOutput(NamedTuple):
    """One evaluation of the law: the command and the paper's error variables."""

    tau: np.ndarray
    """[τ_u (N), τ_q (N·m), τ_r (N·m)], body frame."""
    z1: np.ndarray
    """z1 (M,) [s]."""
    z2: float
    """z2 [m/s]."""
    z3: np.ndarray
    """z3 (2,) [rad/s]."""
    V1: float
    """V1 = ½ z1ᵀ H_L z1 = ½‖d − d_d‖² (dimensionless)."""
    V3: float
    """V3 = V1 + ½‖z3‖²."""
    omega_d: np.ndarray
    """ω_d (3,) [rad/s]."""
    d: np.ndarray
    """d = −H_Q⁻¹ H_Rᵀ Δ, direction to the pinger, body frame (unit for the law's input Δ_eq)."""
    d_d: np.ndarray
    """d_d, desired direction of the ground velocity, body frame."""


@njit(cache=True, error_model="numpy")
def desired_direction(v_c: Vec3, Vd: float) -> tuple[Vec3, Vec3, float]:
    """v_R = [V_d, 0, 0], and d_d = (v_R + v_c)/‖v_R + v_c‖ with its norm (Section V)."""
    v_R = (Vd, 0.0, 0.0)
    w = add(v_R, v_c)
    n = norm(w)
    return v_R, div(w, n), n


@njit(cache=True, error_model="numpy")
def omega_c(Pz1: Vec3, d_d: Vec3, v_c: Vec3, n: float) -> Vec3:
    """ω_c = H_Q⁻¹H_Rᵀz1 − [(H_Q⁻¹H_Rᵀz1)ᵀ d_d / ‖v_R + v_c‖] v_c (Section V), given P z1."""
    return sub(Pz1, scale(dot(Pz1, d_d) / n, v_c))


@njit(cache=True, error_model="numpy")
def omega_d_rate(d: Vec3, v_c: Vec3, omega: Vec3, Vd: float, K1: Vec3) -> Vec3:
    """ω̇_d [rad/s²], the derivative of ω_d = −K1 S(e1) ω_c along the paper's kinematics.

    Derived here (the paper omits it for Section V) from, with ``a = P z1 = d_d − d``,
    ``s = aᵀ d_d``, ``w = v_R + v_c``, ``n = ‖w‖``:

    - ``ḋ = −S(ω) d`` (source direction constant in {I}, plane wave),
    - ``v̇_c = −S(ω) v_c`` (current constant in {I}), ``ṅ = wᵀ v̇_c / n``,
    - ``ḋ_d = −S(ω) d_d + (v_Rᵀ S(ω) v_c / n²) d_d + S(ω) v_R / n`` (as printed in Section V),
    - ``ω̇_c = ȧ − (ṡ/n − s ṅ/n²) v_c − (s/n) v̇_c`` with ``ȧ = ḋ_d − ḋ``, ``ṡ = ȧᵀ d_d + aᵀ ḋ_d``,

    and ``ω̇_d = −K1 S(e1) ω̇_c``. At ``v_c = 0`` this is Section IV's printed
    ``ω̇_d = K1 S(e1) S(ω) H_Q⁻¹ H_Rᵀ Δ``. ``d`` is −PΔ; ``v_c``, ``ω`` body frame.
    """
    v_R, d_d, n = desired_direction(v_c, Vd)
    a = sub(d_d, d)
    s = dot(a, d_d)
    d_dot = neg(cross(omega, d))
    vc_dot = neg(cross(omega, v_c))
    n_dot = dot(add(v_R, v_c), vc_dot) / n
    dd_dot = add(
        add(neg(cross(omega, d_d)), scale(dot(v_R, cross(omega, v_c)) / (n * n), d_d)),
        div(cross(omega, v_R), n),
    )
    a_dot = sub(dd_dot, d_dot)
    s_dot = dot(a_dot, d_d) + dot(a, dd_dot)
    wc_dot = sub(sub(a_dot, scale(s_dot / n - s * n_dot / (n * n), v_c)), scale(s / n, vc_dot))
    return neg(mul(K1, cross(_E1, wc_dot)))


@njit(cache=True, error_model="numpy")
def omega_d_dot(d: np.ndarray, v_c: np.ndarray, omega: np.ndarray, Vd: float, K1: np.ndarray) -> np.ndarray:
    """:func:`omega_d_rate` (ω̇_d [rad/s²]) of arrays (3,), as an array."""
    return np.array(omega_d_rate(vec3(d), vec3(v_c), vec3(omega), Vd, vec3(K1)))


#: E = diag(0, 1, 1): picks sway and heave.
_SWAY_HEAVE = (0.0, 1.0, 1.0)


@njit(cache=True, error_model="numpy")
def water_rate(v_r: Vec3, omega: Vec3, R: Mat3, z2: float, k2: float, veh: VehicleParams) -> Vec3:
    """v̇_r [m/s²], body frame, as the closed loop makes it: what :func:`compensation` needs.

    Sway and heave are eq. (10)'s rows (no input acts on them)::

        m_v v̇_r,y = m_w w_r p − m_u u_r r − (Y_v + Y_|v|v |v_r|) v_r − g_v,y(R)
        m_w v̇_r,z = m_u u_r q − m_v v_r p − (Z_w + Z_|w|w |w_r|) w_r − g_v,z(R)

    i.e. ``E v̇_r = E M⁻¹ [S(M v_r) ω − D_v(v_r) v_r − g_v(R)]`` with ``E = diag(0, 1, 1)``; surge is
    what eq. (11) imposes, ``u̇_r = −k2 z2`` (so ω̇_d needs no τ: no algebraic loop).
    """
    v_r_dot, _ = accelerations(v_r, omega, R, (0.0, 0.0, 0.0), veh)
    return -k2 * z2, v_r_dot[1], v_r_dot[2]


@njit(cache=True, error_model="numpy")
def water_acceleration(
    v_r: np.ndarray, omega: np.ndarray, R: np.ndarray, z2: float, k2: float, veh: VehicleParams
) -> np.ndarray:
    """:func:`water_rate` (v̇_r [m/s²]) of arrays, as an array (3,)."""
    return np.array(water_rate(vec3(v_r), vec3(omega), mat3(R), z2, k2, veh))


@njit(cache=True, error_model="numpy")
def compensation(
    d: Vec3, v_c: Vec3, v_r: Vec3, v_r_dot: Vec3, omega: Vec3, Vd: float, M: Vec3
) -> tuple[Vec3, float, Vec3, Vec3]:
    """Beyond the paper: the law's direction terms with d_d built from the sway and heave through water.

    Returns ``(d_d, n, c̃, dc̃/dt)`` (tuples); the law then uses ``ω_d = −K̄1 c̃``, ``ω̇_d = −K̄1 dc̃/dt`` and the
    cross term ``−(V_d/n) c̃`` of eq. (13) where the paper has ``S(e1) ω_c``
    (``K̄1 = diag(0, k12, k13)``). Inputs, body frame: ``d`` unit direction to the pinger, ``v_c``
    current [m/s], ``v_r`` and ``v_r_dot`` (:func:`water_rate`) [m/s, m/s²], ``ω``
    [rad/s], ``M`` diag of the mass matrix [kg].

    Derivation. With ``ρ = E v_r = [0, v_r,y, v_r,z]ᵀ``, ``v_R' = V_d e1 + ρ``, ``w = v_R' + v_c``,
    ``n = ‖w‖``, ``d_d = w/n`` (at ``u_r = V_d``, ``w`` is the velocity over ground), ``a = d_d − d =
    P z1``, ``s = aᵀd_d`` and ``g = a − s d_d`` (the part of a across d_d):

    - ``ẇ = ρ̇ − S(ω) v_c = −S(ω) w + S(ω) v_R' + ρ̇``, so ``ḋ_d = (I − d_d d_dᵀ) ẇ / n =
      −S(ω) d_d + (I − d_d d_dᵀ)(S(ω) v_R' + ρ̇)/n``; with ``ρ̇ = 0`` and ``v_R' = v_R`` this is the
      paper's printed ḋ_d;
    - ``V̇1 = aᵀ(ḋ_d + S(ω) d) = gᵀ(S(ω) v_R' + ρ̇)/n`` and ``gᵀ S(ω) v_R' = ωᵀ (v_R' × ω_c)`` with
      the printed ``ω_c = a − (s/n) v_c`` (since ``g = ω_c − (s/n) v_R'``);
    - ``ρ̇ = E M⁻¹ [S(M v_r) ω + f]`` with ``f = −D_v(v_r) v_r − g_v(R)`` (:func:`water_rate`),
      so ``gᵀρ̇ = −ωᵀ (M v_r × M⁻¹E g) + gᵀ b``, ``b = E M⁻¹ f``.

    Hence ``V̇1 = (1/n)(ωᵀ c + gᵀ b)`` with ``c = v_R' × ω_c − M v_r × M⁻¹ E g = V_d c̃``. In the
    paper's law d_d does not depend on v_r (no ρ in v_R', no ρ̇ term), so ``c = V_d S(e1) ω_c`` and
    ``V̇1 = (V_d/n) ωᵀ S(e1) ω_c`` as printed. The second term of c is the sway and heave that turning
    itself makes (eq. 9's ``u r``, ``u q``): the velocity over ground turns slower than the nose, by
    about ``1 − m_u/m_v`` at ``u_r = V_d``, and c weakens the turn demand to match (0.45 for
    sirene_like: slower turns, a longer path; with ``m_u ≥ m_v`` the option is not meant for the
    vehicle). With
    ``ω = p e1 + B_ω(z3 + B_ωᵀω_d)`` and eq. (13)'s cross term ``−(V_d/n) c̃``:

        V̇3 = −(V_d/n) c̃ᵀ K̄1 c̃ − z3ᵀ K3 z3 + Π,   Π = (p c_x + gᵀ b)/n,
        c_x = ρ_y g_z (1 − m_v/m_w) − ρ_z g_y (1 − m_w/m_v)

    (``c_x`` is ``e1ᵀc``; it vanishes under the paper's ``m_v = m_w``, so the uncontrolled roll rate
    does not enter). ``Π`` is what the option pays: ``|Π| ≤ ‖g‖ ‖b‖ / n ≤ ‖a‖ ‖b‖ / n`` (m_v = m_w),
    where ``b`` is the sway/heave acceleration that rotation does not cause (drag and the
    hydrostatic force, :func:`water_rate` at ω = 0). It is zero where sway and heave are at
    their drag–hydrostatic balance, and there V̇3 ≤ 0 as for the paper's law; elsewhere V̇3 is not
    signed. It is a bound, not a proof of stability: ``b`` decays with the sway/heave transient
    (time constant ``m_w/Z_w``, seconds), not at a rate the law sets.

    Time derivatives (``ḋ = −S(ω) d``, ``v̇_c = −S(ω) v_c``, ``v̇_r`` given) follow the product rule
    through the same chain: ``ṅ = wᵀẇ/n``, ``ȧ = ḋ_d − ḋ``, ``ṡ = ȧᵀd_d + aᵀḋ_d``,
    ``ω̇_c = ȧ − (ṡ/n − s ṅ/n²) v_c − (s/n) v̇_c``, ``ġ = ȧ − ṡ d_d − s ḋ_d``,
    ``ċ = ρ̇ × ω_c + v_R' × ω̇_c − M v̇_r × M⁻¹E g − M v_r × M⁻¹E ġ``. Tests compare them with finite
    differences.
    """
    rho_dot = mul(v_r_dot, _SWAY_HEAVE)
    v_R = (Vd, v_r[1], v_r[2])
    vc_dot = neg(cross(omega, v_c))
    w = add(v_R, v_c)
    w_dot = add(rho_dot, vc_dot)
    n = norm(w)
    n_dot = dot(w, w_dot) / n
    d_d = div(w, n)
    dd_dot = sub(div(w_dot, n), scale(n_dot / n, d_d))
    a = sub(d_d, d)
    a_dot = add(dd_dot, cross(omega, d))
    s = dot(a, d_d)
    s_dot = dot(a_dot, d_d) + dot(a, dd_dot)
    w_c = sub(a, scale(s / n, v_c))
    wc_dot = sub(sub(a_dot, scale(s_dot / n - s * n_dot / (n * n), v_c)), scale(s / n, vc_dot))
    g = sub(a, scale(s, d_d))
    g_dot = sub(sub(a_dot, scale(s_dot, d_d)), scale(s, dd_dot))
    m = mul(M, v_r)
    h = diag_solve(M, mul(_SWAY_HEAVE, g))
    h_dot = diag_solve(M, mul(_SWAY_HEAVE, g_dot))
    c = sub(cross(v_R, w_c), cross(m, h))
    c_dot = sub(sub(add(cross(rho_dot, w_c), cross(v_R, wc_dot)), cross(mul(M, v_r_dot), h)), cross(m, h_dot))
    return d_d, n, div(c, Vd), div(c_dot, Vd)


@njit(cache=True, error_model="numpy")
def compensated_direction(
    d: np.ndarray,
    v_c: np.ndarray,
    v_r: np.ndarray,
    v_r_dot: np.ndarray,
    omega: np.ndarray,
    Vd: float,
    M: np.ndarray,
) -> tuple[np.ndarray, float, np.ndarray, np.ndarray]:
    """:func:`compensation` of arrays: ``(d_d, n, c̃, dc̃/dt)`` with the vectors as arrays (3,)."""
    d_d, n, c, c_dot = compensation(vec3(d), vec3(v_c), vec3(v_r), vec3(v_r_dot), vec3(omega), Vd, vec3(M))
    return np.array(d_d), n, np.array(c), np.array(c_dot)


LawTerms = tuple[Vec3, float, tuple[float, float], float, float, Vec3, Vec3, Vec3]
"""``(tau, z2, z3, V1, V3, omega_d, d, d_d)`` of one evaluation of :func:`law` (tuples)."""


@njit(cache=True, error_model="numpy")
def law(
    z1: np.ndarray,
    tdoa: np.ndarray,
    v: Vec3,
    v_r: Vec3,
    omega: Vec3,
    R: Mat3,
    usbl: UsblModel,
    veh: VehicleParams,
    gains: ControlGains,
) -> LawTerms:
    """Eqs. (11) and (13) (eqs. (6) and (7) at zero current / ``use_current=False``); z1 into ``z1``.

    With ``gains.saturate`` τ is clipped to ``veh.limits``. Writes z1 (M,) [s] into ``z1`` and returns
    ``(tau, z2, z3, V1, V3, omega_d, d, d_d)`` as in :class:`ControlOutput`. Units: Δ [s],
    velocities [m/s] and ω [rad/s] in the body frame, ``R`` {B}→{I} (rows); τ_u [N], τ_q, τ_r [N·m].
    With ``gains.heave_compensation`` (beyond the paper) d_d, ω_d, ω̇_d and the cross term of (13)
    come from :func:`compensation`; everything else is the same.
    """
    d = direction_of(usbl.P, tdoa)  # d = −H_Q⁻¹ H_Rᵀ Δ = −P Δ
    terms = law_of_direction(d, v, v_r, omega, R, veh, gains)
    z1_into(z1, tdoa, terms[7], usbl)
    return terms


@njit(cache=True, error_model="numpy")
def z1_into(z1: np.ndarray, tdoa: np.ndarray, d_d: Vec3, usbl: UsblModel) -> None:
    """The error variable z1 = Δ + H_R d_d / Vp (M,) [s] into ``z1``; Δ ``tdoa`` (M,) [s], ``d_d`` body."""
    tdoa_from_direction_into(z1, usbl.H_R, usbl.Vp, d_d)  # eq. (4) of d_d: −H_R d_d / Vp
    for i in range(z1.shape[0]):
        z1[i] = tdoa[i] - z1[i]


@njit(cache=True, error_model="numpy")
def law_of_direction(
    d: Vec3, v: Vec3, v_r: Vec3, omega: Vec3, R: Mat3, veh: VehicleParams, gains: ControlGains
) -> LawTerms:
    """:func:`law` given the direction ``d`` = −P Δ of its input (3,), body frame; z1 is not formed.

    The law needs z1 only as P z1 = d_d − d (below), so this is all of it but the M-vector z1
    itself, which :func:`z1_into` gives from Δ and the returned d_d. For a caller that has d
    already: the simulation, whose input Δ_eq is the plane wave of a unit direction, so that −P Δ_eq
    is that direction (P H_R = Vp I), and which needs z1 only on the steps it logs.
    """
    Vd = gains.desired_speed
    v_c = sub(v, v_r) if gains.use_current else (0.0, 0.0, 0.0)
    z2 = v_r[0] - Vd
    K1 = vec3(gains.K1)

    # Eq. (11) (eq. 6): surge force, with the hydrostatic surge force g_v in the NED sign.
    Mv = mul(vec3(veh.M), v_r)
    f_u = add(add(cross(omega, Mv), drag(v_r, veh.D_lin, veh.D_quad)), hydrostatic_force(R, veh.W, veh.B))
    surge = f_u[0]
    tau_u = surge - veh.M[0] * gains.k2 * z2

    if gains.heave_compensation:
        v_r_dot = water_rate(v_r, omega, R, z2, gains.k2, veh)
        d_d, n, grad, grad_dot = compensation(d, v_c, v_r, v_r_dot, omega, Vd, vec3(veh.M))
        K1_bar = mul(K1, _SWAY_HEAVE)  # K̄1: no roll-rate demand (p is not actuated)
        omega_d = neg(mul(K1_bar, grad))
        wd_dot = neg(mul(K1_bar, grad_dot))
    else:
        _, d_d, n = desired_direction(v_c, Vd)
        # P z1 = d_d − d (see below); ω_c and S(e1) ω_c of Section V.
        grad = cross(_E1, omega_c(sub(d_d, d), d_d, v_c, n))
        omega_d = neg(mul(K1, grad))
        wd_dot = omega_d_rate(d, v_c, omega, Vd, K1)

    # Error variables and Lyapunov functions. z1 = Δ + H_R d_d / Vp (:func:`z1_into`) enters only as
    # P z1 = P Δ + P H_R d_d / Vp = d_d − d, because P H_R = H_Q⁻¹ H_Rᵀ H_R = Vp I (exact algebra;
    # saves a 3×M product on every evaluation; a test checks it against P @ z1).
    Pz1 = sub(d_d, d)
    z3 = (omega[1] - omega_d[1], omega[2] - omega_d[2])
    V1 = 0.5 * dot(Pz1, Pz1)
    V3 = V1 + 0.5 * fma(z3[1], z3[1], fma(z3[0], z3[0], 0.0))  # ½ z3ᵀz3, accumulated as :func:`dot`

    # Eq. (13) (eq. 7): pitch and yaw torques. B_ω^T x = x[1:], (B_ω^T J^-1 B_ω)^-1 = diag(J_yy, J_zz).
    J = vec3(veh.J)
    n_w = add(
        add(add(cross(v_r, Mv), cross(omega, mul(J, omega))), drag(omega, veh.Dw_lin, veh.Dw_quad)),
        hydrostatic_moment(R, veh.r_B, veh.B),
    )
    inner = sub(add(diag_solve(J, n_w), wd_dot), scale(Vd / n, grad))
    tau_q = J[1] * (inner[1] - gains.K3[0] * z3[0])
    tau_r = J[2] * (inner[2] - gains.K3[1] * z3[1])

    tau = (tau_u, tau_q, tau_r)
    if gains.saturate:
        lim = veh.limits
        tau = (_clip(tau_u, lim[0]), _clip(tau_q, lim[1]), _clip(tau_r, lim[2]))
    return tau, z2, z3, V1, V3, omega_d, d, d_d


@njit(cache=True, error_model="numpy")
def _clip(x: float, limit: float) -> float:
    """``x`` clipped to ``[−limit, limit]`` (NaN stays NaN)."""
    return np.minimum(np.maximum(x, -limit), limit)


@njit(cache=True, error_model="numpy")
def homing_law(
    tdoa: np.ndarray,
    v: np.ndarray,
    v_r: np.ndarray,
    omega: np.ndarray,
    R: np.ndarray,
    usbl: UsblModel,
    veh: VehicleParams,
    gains: ControlGains,
) -> tuple[np.ndarray, np.ndarray, float, np.ndarray, float, float, np.ndarray, np.ndarray, np.ndarray]:
    """:func:`law` of arrays: ``(tau, z1, z2, z3, V1, V3, omega_d, d, d_d)`` as in :class:`ControlOutput`."""
    z1 = np.empty(tdoa.shape[0])
    terms = law(z1, tdoa, vec3(v), vec3(v_r), vec3(omega), mat3(R), usbl, veh, gains)
    tau, z2, z3, V1, V3, omega_d, d, d_d = terms
    return np.array(tau), z1, z2, np.array(z3), V1, V3, np.array(omega_d), np.array(d), np.array(d_d)


class HomingController:
    """The law bound to one array, vehicle and gain set: what the controller node and re-runs call.

    >>> ctl = HomingController(array.model, vehicle, gains)   # doctest: +SKIP
    >>> out = ctl.compute(tdoa, v, v_r, omega, R)             # doctest: +SKIP
    >>> out.tau                                               # [τ_u N, τ_q N·m, τ_r N·m]
    """

    def __init__(self, usbl: UsblModel, vehicle: VehicleParams, gains: ControlGains):
        """Bind the law to an array model, a vehicle and its settings (``gains.saturate`` clips τ)."""
        self.usbl = usbl
        self.vehicle = vehicle
        self.gains = gains

    def compute(self, tdoa: Any, v: Any, v_r: Any, omega: Any, R: Any) -> ControlOutput:
        """Evaluate the law on one set of measurements (see :func:`homing_law` for units)."""
        out = homing_law(
            np.asarray(tdoa, dtype=float),
            np.asarray(v, dtype=float),
            np.asarray(v_r, dtype=float),
            np.asarray(omega, dtype=float),
            np.asarray(R, dtype=float),
            self.usbl,
            self.vehicle,
            self.gains,
        )
        return ControlOutput(*out)
