"""The homing law (Sections IV and V): identities, ω̇_d against finite differences, V̇3 ≤ 0."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from auv_homing_ros.core.control import (
    ControlGains,
    HomingController,
    homing_law,
    law,
    law_of_direction,
    omega_d_dot,
    z1_into,
)
from auv_homing_ros.core.geometry import (
    quat_derivative,
    quat_normalize,
    rot_from_quat,
    rot_from_rpy,
    rotation,
)
from auv_homing_ros.core.usbl import UsblArray, semi_spherical_array
from auv_homing_ros.core.vehicle import VehicleParams, vehicle_accelerations
from auv_homing_ros.settings.files import load_vehicle
from auv_homing_ros.settings.scenario import load_scenario
from auv_homing_ros.settings.values import control_gains

ARRAY = UsblArray.create(semi_spherical_array(), (2.0, 0.0, 0.0), 1500.0)
MODEL = ARRAY.model
VEHICLE = load_vehicle("sirene_like")
#: sirene_like 1 % positively buoyant: the law's V̇3 does not depend on W − B (eq. 11 compensates
#: the surge part of the hydrostatic force; V3 does not depend on v_r).
BUOYANT = VEHICLE._replace(B=1.01 * VEHICLE.W)
E1 = np.array([1.0, 0.0, 0.0])


def gains(use_current: bool = True, K1: tuple[float, float, float] = (0.0, 1e-4, 1e-4)) -> ControlGains:
    """The registry's defaults (Section VI: V_d = 2 m/s, k2 = 0.025, K3 = diag(40, 40), no saturation)."""
    g = control_gains({})
    assert (g.desired_speed, g.k2, list(g.K3), g.saturate) == (2.0, 0.025, [40.0, 40.0], False)
    return g._replace(K1=np.array(K1, dtype=float), use_current=use_current)


small = st.floats(-1.0, 1.0, allow_nan=False)
vec3 = st.tuples(small, small, small).map(np.array)
unit = vec3.filter(lambda v: np.linalg.norm(v) > 0.1).map(lambda v: v / np.linalg.norm(v))
quat = (
    st.tuples(small, small, small, small)
    .filter(lambda q: np.linalg.norm(q) > 0.1)
    .map(lambda q: np.array(q) / np.linalg.norm(q))
)


def feasible_current(v_c: np.ndarray) -> np.ndarray:
    """Scale a current so that V_d + v_c,x > 0 with margin (the paper's feasibility condition)."""
    return 0.9 * v_c if (2.0 + v_c[0]) > 0.5 else v_c * 0.2


def test_P_z1_identity() -> None:
    """P z1 = d_d − d (used by the law instead of the product P z1)."""
    rng = np.random.default_rng(1)
    for _ in range(20):
        tdoa = ARRAY.tdoa_from_direction(rng.normal(size=3))
        v, v_r = rng.normal(size=3), np.array([2.0, 0.1, 0.0])
        out = HomingController(MODEL, VEHICLE, gains()).compute(
            tdoa, v, v_r, rng.normal(size=3) * 0.1, np.eye(3)
        )
        np.testing.assert_allclose(MODEL.P @ out.z1, out.d_d - out.d, atol=1e-12)
        assert pytest.approx(0.5 * np.sum((out.d - out.d_d) ** 2), rel=1e-12) == out.V1


def test_law_of_direction_is_the_law_given_its_fit() -> None:
    """law(Δ) and law_of_direction(d = −P Δ) give the same terms, bit for bit; z1_into its z1."""
    rng = np.random.default_rng(2)
    for _ in range(20):
        tdoa = ARRAY.tdoa_from_direction(rng.normal(size=3)) + 1e-7 * rng.normal(size=MODEL.P.shape[1])
        d = tuple(-(MODEL.P @ tdoa))
        v, v_r, omega = tuple(rng.normal(size=3)), (2.0, 0.1, 0.0), tuple(0.1 * rng.normal(size=3))
        R = rotation(tuple(quat_normalize(rng.normal(size=4))))
        z1_a, z1_b = np.zeros(MODEL.P.shape[1]), np.zeros(MODEL.P.shape[1])
        a = law(z1_a, tdoa, v, v_r, omega, R, MODEL, VEHICLE, gains())
        d_fit = a[6]
        np.testing.assert_allclose(d_fit, d, rtol=1e-12, atol=1e-15)
        b = law_of_direction(d_fit, v, v_r, omega, R, VEHICLE, gains())
        for x, y in zip(a, b, strict=True):
            np.testing.assert_array_equal(np.asarray(x), np.asarray(y))
        z1_into(z1_b, tdoa, b[7], MODEL)
        np.testing.assert_array_equal(z1_a, z1_b)
        np.testing.assert_allclose(z1_b, tdoa + MODEL.H_R @ np.asarray(b[7]) / MODEL.Vp, rtol=0, atol=1e-15)


@settings(max_examples=200, deadline=None)
@given(d=unit, v_r=vec3, omega=vec3, q=quat)
def test_section_v_at_zero_current_is_section_iv(
    d: np.ndarray, v_r: np.ndarray, omega: np.ndarray, q: np.ndarray
) -> None:
    """With v = v_r (no current) the Section V law (11, 13) gives exactly the Section IV law (6, 7)."""
    tdoa = ARRAY.tdoa_from_direction(d)
    R = rot_from_quat(q)
    a = homing_law(tdoa, v_r, v_r, 0.1 * omega, R, MODEL, VEHICLE, gains(True))
    b = homing_law(tdoa, v_r, v_r, 0.1 * omega, R, MODEL, VEHICLE, gains(False))
    for x, y in zip(a, b, strict=True):
        np.testing.assert_allclose(x, y, rtol=1e-13, atol=1e-15)
    # and Section IV's printed ω_d = −K1 S(e1) H_Q⁻¹H_Rᵀ Δ and ω̇_d = K1 S(e1) S(ω) H_Q⁻¹H_Rᵀ Δ
    K1 = gains().K1
    PD = MODEL.P @ tdoa
    np.testing.assert_allclose(a[6], -K1 * np.cross(E1, PD), atol=1e-15)
    np.testing.assert_allclose(
        omega_d_dot(-PD, np.zeros(3), 0.1 * omega, 2.0, K1),
        K1 * np.cross(E1, np.cross(0.1 * omega, PD)),
        atol=1e-15,
    )


def omega_d_of(d: np.ndarray, v_c: np.ndarray, K1: np.ndarray) -> np.ndarray:
    """ω_d from the law itself, for a plane wave from direction d and current v_c (body frame)."""
    tdoa = ARRAY.tdoa_from_direction(d)
    v_r = np.array([2.0, 0.0, 0.0])
    return homing_law(tdoa, v_r + v_c, v_r, np.zeros(3), np.eye(3), MODEL, VEHICLE, gains(True, tuple(K1)))[6]


@settings(max_examples=200, deadline=None)
@given(d=unit, v_c=vec3, omega=vec3, k12=st.floats(1e-4, 1.0), k13=st.floats(1e-4, 1.0))
def test_omega_d_dot_matches_finite_difference(
    d: np.ndarray, v_c: np.ndarray, omega: np.ndarray, k12: float, k13: float
) -> None:
    """Analytic ω̇_d equals the central difference of ω_d along ḋ = −S(ω)d, v̇_c = −S(ω)v_c."""
    v_c = feasible_current(v_c)
    K1 = np.array([0.0, k12, k13])
    h = 1e-6
    fd = (
        omega_d_of(d - h * np.cross(omega, d), v_c - h * np.cross(omega, v_c), K1)
        - omega_d_of(d + h * np.cross(omega, d), v_c + h * np.cross(omega, v_c), K1)
    ) / (2 * h)
    analytic = omega_d_dot(d, v_c, omega, 2.0, K1)
    scale = max(np.abs(fd).max(), 1e-9 * max(k12, k13))
    # central difference: O(h²) truncation plus ~1e-16/h rounding
    np.testing.assert_allclose(analytic, fd, atol=1e-5 * scale + 1e-8 * max(k12, k13))


def closed_loop_V3(
    q: np.ndarray,
    v_r: np.ndarray,
    omega: np.ndarray,
    d_I: np.ndarray,
    v_c_I: np.ndarray,
    g: ControlGains,
    veh: VehicleParams = VEHICLE,
) -> tuple[float, np.ndarray]:
    """V3 and the closed-loop state derivative, for a plane wave from the inertial direction d_I."""
    R = rot_from_quat(q)
    tdoa = ARRAY.tdoa_from_direction(R.T @ d_I)
    v = v_r + R.T @ v_c_I
    tau, _z1, _z2, _z3, _V1, V3, *_ = homing_law(tdoa, v, v_r, omega, R, MODEL, veh, g)
    acc = vehicle_accelerations(v_r, omega, R, tau, veh)
    return V3, np.concatenate([quat_derivative(q, omega), acc])


@pytest.mark.parametrize("veh", [VEHICLE, BUOYANT], ids=["neutral", "buoyant_1pct"])
@pytest.mark.parametrize("use_current", [True, False])
@settings(max_examples=200, deadline=None)
@given(q=quat, d_I=unit, v_c_I=vec3, v_r=vec3, omega=vec3)
def test_V3_decreases_at_random_states(
    veh: VehicleParams,
    use_current: bool,
    q: np.ndarray,
    d_I: np.ndarray,
    v_c_I: np.ndarray,
    v_r: np.ndarray,
    omega: np.ndarray,
) -> None:
    """Along the closed loop (model 10 + law 11/13, or 2 + 6/7 at zero current), V̇3 ≤ 0 and equals
    the paper's −(V_d/‖v_R+v_c‖)(S(e1)ω_c)ᵀK1(S(e1)ω_c) − z3ᵀK3z3 (central difference in time), for
    the neutral vehicle and for a 1 % buoyant one."""
    v_c_I = feasible_current(v_c_I) if use_current else np.zeros(3)
    omega = 0.05 * omega
    g = gains(use_current, (0.0, 0.05, 0.05))
    _, xdot = closed_loop_V3(q, v_r, omega, d_I, v_c_I, g, veh)
    h = 1e-5

    def at(sign: float) -> float:
        qs = quat_normalize(q + sign * h * xdot[0:4])
        state = (v_r + sign * h * xdot[4:7], omega + sign * h * xdot[7:10])
        return closed_loop_V3(qs, *state, d_I, v_c_I, g, veh)[0]

    V3_dot = (at(1.0) - at(-1.0)) / (2 * h)
    # The paper's expression, from the law's own variables.
    R = rot_from_quat(q)
    v_c = R.T @ v_c_I
    out = HomingController(MODEL, veh, g).compute(
        ARRAY.tdoa_from_direction(R.T @ d_I), v_r + v_c, v_r, omega, R
    )
    n = np.linalg.norm(np.array([2.0, 0, 0]) + v_c)
    w_c = (out.d_d - out.d) - (np.dot(out.d_d - out.d, out.d_d) / n) * v_c
    s = np.cross(E1, w_c)
    expected = -(2.0 / n) * s @ (g.K1 * s) - out.z3 @ (g.K3 * out.z3)
    assert expected <= 0.0
    assert V3_dot == pytest.approx(expected, rel=1e-4, abs=1e-9)


def test_omega_d_dot_along_a_simulated_trajectory() -> None:
    """ω̇_d from the law equals the finite difference of ω_d along a simulated paper trajectory.

    The attitude history is the simulated one; d(t) = R(t)ᵀ d_I and v_c(t) = R(t)ᵀ v_c,I are those of a
    source at infinity (the paper's assumption, under which ω̇_d is derived).
    """
    from auv_homing_ros.simulation.run import simulate

    scn = load_scenario("paper_section6", ["scenario.duration=60", "sim.log_period=0.01"])
    log = simulate(scn).log
    q = np.stack([log["qw"], log["qx"], log["qy"], log["qz"]], axis=1)
    omega = np.stack([log["p"], log["q"], log["r"]], axis=1)
    t = log["t"]
    d_I = np.array([500.0, 500.0, 450.0]) / np.linalg.norm([500.0, 500.0, 450.0])
    v_c_I = np.array(scn.get("scenario.current"))
    K1 = np.array([0.0, 0.05, 0.05])
    w_d = np.array([omega_d_of(rot_from_quat(qk).T @ d_I, rot_from_quat(qk).T @ v_c_I, K1) for qk in q])
    checked = 0
    # from t = 0.5 s: the first tens of ms are the fast z3 transient (K3 = 40/s),
    # too fast for a 10 ms difference
    for k in range(51, len(t) - 1, 50):
        fd = (w_d[k + 1] - w_d[k - 1]) / (t[k + 1] - t[k - 1])
        Rk = rot_from_quat(q[k])
        analytic = omega_d_dot(Rk.T @ d_I, Rk.T @ v_c_I, omega[k], 2.0, K1)
        np.testing.assert_allclose(analytic, fd, atol=2e-3 * np.abs(fd).max() + 1e-10)
        checked += 1
    assert checked > 5
    assert np.abs(w_d).max() > 1e-4  # the trajectory does turn


def test_saturation_clips_to_the_vehicle_limits() -> None:
    tdoa = ARRAY.tdoa_from_direction(np.array([0.0, 1.0, 0.0]))
    v_r = np.array([0.0, 0.0, 0.0])
    free = HomingController(MODEL, VEHICLE, gains()).compute(tdoa, v_r, v_r, np.array([0, 0, 0.5]), np.eye(3))
    held = HomingController(MODEL, VEHICLE, gains()._replace(saturate=True)).compute(
        tdoa, v_r, v_r, np.array([0, 0, 0.5]), np.eye(3)
    )
    assert np.abs(free.tau).max() > VEHICLE.limits.max()
    assert np.all(np.abs(held.tau) <= VEHICLE.limits)


def test_rpy_round_trip() -> None:
    from auv_homing_ros.core.geometry import quat_from_rot, rpy_from_rot

    R = rot_from_rpy(0.1, -0.4, 2.5)
    np.testing.assert_allclose(rpy_from_rot(R), [0.1, -0.4, 2.5], atol=1e-12)
    np.testing.assert_allclose(rot_from_quat(quat_from_rot(R)), R, atol=1e-12)
