"""The heave-compensation option of the law (beyond the paper): its derivatives, its V̇3, its runs.

The option builds d_d from v_R' = [V_d, v_r,y, v_r,z]ᵀ (see ``compensated_direction``). Its V̇3 is
the paper's negative semi-definite expression plus Π = (p c_x + gᵀb)/n; these tests check that
identity along the closed loop at random states (the derivation, term by term, recomputed here
from the definitions), that V̇3 ≤ 0 where Π = 0, ω̇_d against finite differences, and closed-loop
runs of non-neutral vehicles in the paper scenario.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from auv_homing_ros.commands.sil_files import SilOptions, write_run_files
from auv_homing_ros.core.control import (
    ControlGains,
    HomingController,
    compensated_direction,
    homing_law,
    water_acceleration,
)
from auv_homing_ros.core.geometry import quat_derivative, quat_normalize, rot_from_quat
from auv_homing_ros.core.usbl import UsblArray, semi_spherical_array
from auv_homing_ros.core.vehicle import VehicleParams, vehicle_accelerations
from auv_homing_ros.settings.files import load_vehicle
from auv_homing_ros.settings.scenario import load_scenario
from auv_homing_ros.simulation.batch import simulate_scenarios
from auv_homing_ros.simulation.run import SimResult, simulate
from auv_homing_ros.supervision.supervisor import Supervisor

ARRAY = UsblArray.create(semi_spherical_array(), (2.0, 0.0, 0.0), 1500.0)
MODEL = ARRAY.model
NEUTRAL = load_vehicle("sirene_like")
BUOYANT = NEUTRAL._replace(B=1.01 * NEUTRAL.W)
#: m_v ≠ m_w: the roll rate enters V̇3 through c_x (the paper's proof assumes m_v = m_w).
UNEQUAL = BUOYANT._replace(M=np.array([2200.0, 3000.0, 4500.0]))
E = np.array([0.0, 1.0, 1.0])
VD = 2.0

small = st.floats(-1.0, 1.0, allow_nan=False)
vec3 = st.tuples(small, small, small).map(np.array)
unit = vec3.filter(lambda v: np.linalg.norm(v) > 0.1).map(lambda v: v / np.linalg.norm(v))
quat = (
    st.tuples(small, small, small, small)
    .filter(lambda q: np.linalg.norm(q) > 0.1)
    .map(lambda q: np.array(q) / np.linalg.norm(q))
)


def gains(use_current: bool = True, k1: float = 0.05, option: bool = True) -> ControlGains:
    return ControlGains(
        desired_speed=VD,
        K1=np.array([0.3, k1, k1]),  # k11 ≠ 0 on purpose: the option must not demand a roll rate
        k2=0.025,
        K3=np.array([40.0, 40.0]),
        use_current=use_current,
        heave_compensation=option,
    )


def feasible(v_c: np.ndarray) -> np.ndarray:
    """A current with V_d + v_c,x > 0.5 (the paper's feasibility condition, with margin)."""
    return 0.9 * v_c if (VD + v_c[0]) > 0.5 else 0.2 * v_c


def test_option_is_off_by_default() -> None:
    g = ControlGains(
        desired_speed=VD,
        K1=np.array([0.0, 1e-4, 1e-4]),
        k2=0.025,
        K3=np.array([40.0, 40.0]),
        use_current=True,
    )
    assert g.heave_compensation is False


@settings(max_examples=300, deadline=None)
@given(d=unit, v_c=vec3, v_r=vec3, v_r_dot=vec3, omega=vec3)
def test_direction_terms_match_finite_differences(
    d: np.ndarray, v_c: np.ndarray, v_r: np.ndarray, v_r_dot: np.ndarray, omega: np.ndarray
) -> None:
    """dc̃/dt (hence ω̇_d = −K̄1 dc̃/dt) equals the central difference of c̃ along ḋ = −S(ω)d,
    v̇_c = −S(ω)v_c and the given v̇_r; d_d is the unit vector of [V_d, v_r,y, v_r,z] + v_c."""
    v_c = feasible(0.8 * v_c)
    v_r = np.array([VD, 0.0, 0.0]) + 0.5 * v_r

    def grad(sign: float, h: float) -> np.ndarray:
        return compensated_direction(
            d - sign * h * np.cross(omega, d),
            v_c - sign * h * np.cross(omega, v_c),
            v_r + sign * h * v_r_dot,
            v_r_dot,
            omega,
            VD,
            UNEQUAL.M,
        )[2]

    d_d, n, _, c_dot = compensated_direction(d, v_c, v_r, v_r_dot, omega, VD, UNEQUAL.M)
    w = np.array([VD, v_r[1], v_r[2]]) + v_c
    assert n == pytest.approx(np.linalg.norm(w), rel=1e-14)
    np.testing.assert_allclose(d_d, w / np.linalg.norm(w), atol=1e-15)
    h = 1e-6
    fd = (grad(1.0, h) - grad(-1.0, h)) / (2 * h)
    np.testing.assert_allclose(c_dot, fd, atol=1e-6 * max(np.abs(fd).max(), 1.0))


def closed_loop(
    q: np.ndarray,
    v_r: np.ndarray,
    omega: np.ndarray,
    d_I: np.ndarray,
    v_c_I: np.ndarray,
    g: ControlGains,
    veh: VehicleParams,
) -> tuple[float, np.ndarray]:
    """V3 and the closed-loop state derivative (model 10 + law 11/13 with the option)."""
    R = rot_from_quat(q)
    tdoa = ARRAY.tdoa_from_direction(R.T @ d_I)
    tau, _z1, _z2, _z3, _V1, V3, *_ = homing_law(tdoa, v_r + R.T @ v_c_I, v_r, omega, R, MODEL, veh, g)
    acc = vehicle_accelerations(v_r, omega, R, tau, veh)
    return V3, np.concatenate([quat_derivative(q, omega), acc])


def V3_dot_fd(
    q: np.ndarray,
    v_r: np.ndarray,
    omega: np.ndarray,
    d_I: np.ndarray,
    v_c_I: np.ndarray,
    g: ControlGains,
    veh: VehicleParams,
) -> float:
    """V̇3 by a central difference in time along the closed loop."""
    _, xdot = closed_loop(q, v_r, omega, d_I, v_c_I, g, veh)
    h = 1e-5

    def at(sign: float) -> float:
        qs = quat_normalize(q + sign * h * xdot[0:4])
        return closed_loop(qs, v_r + sign * h * xdot[4:7], omega + sign * h * xdot[7:10], d_I, v_c_I, g, veh)[
            0
        ]

    return (at(1.0) - at(-1.0)) / (2 * h)


def expected_V3_dot(
    q: np.ndarray,
    v_r: np.ndarray,
    omega: np.ndarray,
    d_I: np.ndarray,
    v_c_I: np.ndarray,
    g: ControlGains,
    veh: VehicleParams,
) -> tuple[float, float]:
    """(−(V_d/n) c̃ᵀK̄1c̃ − z3ᵀK3z3, Π), recomputed from the definitions of ``compensated_direction``."""
    R = rot_from_quat(q)
    v_c = R.T @ v_c_I if g.use_current else np.zeros(3)
    out = HomingController(MODEL, veh, g).compute(
        ARRAY.tdoa_from_direction(R.T @ d_I), v_r + R.T @ v_c_I, v_r, omega, R
    )
    rho = E * v_r
    v_Rp = np.array([VD, 0.0, 0.0]) + rho
    w = v_Rp + v_c
    n = np.linalg.norm(w)
    d_d = w / n
    np.testing.assert_allclose(out.d_d, d_d, atol=1e-14)
    a = d_d - out.d
    s = a @ d_d
    gvec = a - s * d_d
    w_c = a - (s / n) * v_c
    c = np.cross(v_Rp, w_c) - np.cross(veh.M * v_r, E * gvec / veh.M)
    K1bar = E * g.K1
    np.testing.assert_allclose(out.omega_d, -K1bar * c / VD, atol=1e-14)
    _, m_v, m_w = veh.M
    c_x = rho[1] * gvec[2] * (1 - m_v / m_w) - rho[2] * gvec[1] * (1 - m_w / m_v)
    assert c[0] == pytest.approx(c_x, abs=1e-12)
    # b: the sway/heave acceleration rotation does not cause (drag and the NED hydrostatic force)
    f = -(veh.D_lin + veh.D_quad * np.abs(v_r)) * v_r + R.T @ np.array([0.0, 0.0, veh.W - veh.B])
    b = E * f / veh.M
    negative = -(VD / n) * (c / VD) @ (K1bar * c / VD) - out.z3 @ (g.K3 * out.z3)
    return negative, (omega[0] * c_x + gvec @ b) / n


@pytest.mark.parametrize("veh", [NEUTRAL, BUOYANT, UNEQUAL], ids=["neutral", "buoyant_1pct", "m_v_ne_m_w"])
@pytest.mark.parametrize("use_current", [True, False])
@settings(max_examples=200, deadline=None)
@given(q=quat, d_I=unit, v_c_I=vec3, v_r=vec3, omega=vec3)
def test_V3_dot_is_the_paper_terms_plus_the_bounded_remainder(
    veh: VehicleParams,
    use_current: bool,
    q: np.ndarray,
    d_I: np.ndarray,
    v_c_I: np.ndarray,
    v_r: np.ndarray,
    omega: np.ndarray,
) -> None:
    """Along the closed loop with the option, V̇3 = −(V_d/n)c̃ᵀK̄1c̃ − z3ᵀK3z3 + Π exactly, with
    Π = (p c_x + gᵀb)/n and |Π| ≤ (|p||c_x| + ‖g‖‖b‖)/n (c_x = 0 when m_v = m_w)."""
    v_c_I = feasible(v_c_I) if use_current else np.zeros(3)
    v_r = np.array([VD, 0.0, 0.0]) + 0.5 * v_r
    omega = 0.05 * omega
    g = gains(use_current)
    negative, remainder = expected_V3_dot(q, v_r, omega, d_I, v_c_I, g, veh)
    assert negative <= 0.0
    assert V3_dot_fd(q, v_r, omega, d_I, v_c_I, g, veh) == pytest.approx(
        negative + remainder, rel=1e-4, abs=1e-9
    )


def balanced_sway_heave(R: np.ndarray, veh: VehicleParams) -> np.ndarray:
    """[v_r,y, v_r,z] where the sway/heave drag balances the hydrostatic force at attitude R (b = 0)."""
    force = (R.T @ np.array([0.0, 0.0, veh.W - veh.B]))[1:]
    lin, quad = veh.D_lin[1:], veh.D_quad[1:]
    return np.sign(force) * (-lin + np.sqrt(lin**2 + 4 * quad * np.abs(force))) / (2 * quad)


@pytest.mark.parametrize("veh", [NEUTRAL, BUOYANT], ids=["neutral", "buoyant_1pct"])
@settings(max_examples=200, deadline=None)
@given(q=quat, d_I=unit, v_c_I=vec3, u_r=st.floats(0.5, 3.0), omega=vec3)
def test_V3_does_not_increase_where_sway_and_heave_are_balanced(
    veh: VehicleParams, q: np.ndarray, d_I: np.ndarray, v_c_I: np.ndarray, u_r: float, omega: np.ndarray
) -> None:
    """With m_v = m_w and sway/heave at their drag–hydrostatic balance (b = 0, so Π = 0), the option's
    V̇3 ≤ 0, as the paper's law's everywhere."""
    R = rot_from_quat(q)
    v_r = np.concatenate([[u_r], balanced_sway_heave(R, veh)])
    f = -(veh.D_lin + veh.D_quad * np.abs(v_r)) * v_r + R.T @ np.array([0.0, 0.0, veh.W - veh.B])
    np.testing.assert_allclose(f[1:], 0.0, atol=1e-9)
    g = gains(True)
    negative, remainder = expected_V3_dot(q, v_r, 0.05 * omega, d_I, feasible(v_c_I), g, veh)
    assert remainder == pytest.approx(0.0, abs=1e-12)
    V3_dot = V3_dot_fd(q, v_r, 0.05 * omega, d_I, feasible(v_c_I), g, veh)
    assert V3_dot <= 1e-9
    assert V3_dot == pytest.approx(negative, rel=1e-4, abs=1e-9)


def run_paper(vehicle: str | VehicleParams, option: bool, *overrides: str) -> SimResult:
    """The paper scenario with a vehicle preset (through ``--set vehicle=``) or parameters, and the
    option through its scenario key ``controller.heave_compensation``."""
    preset = [f"vehicle={vehicle}"] if isinstance(vehicle, str) else []
    law = f"controller.heave_compensation={'true' if option else 'false'}"
    scn = load_scenario("paper_section6", [*preset, law, *overrides])
    assert scn.gains.heave_compensation is option
    if not isinstance(vehicle, str):
        scn = dataclasses.replace(scn, vehicle=vehicle)
    return simulate(scn)


def test_omega_d_dot_along_a_simulated_trajectory() -> None:
    """ω̇_d of the option equals the finite difference of its ω_d along a simulated paper trajectory of
    the 1 % buoyant vehicle (v_r from the run, d(t) and v_c(t) those of a source at infinity)."""
    r = run_paper(BUOYANT, True, "scenario.duration=60", "sim.log_period=0.01")
    log = r.log
    veh = r.scenario.vehicle
    assert veh.B > veh.W
    g = r.scenario.gains._replace(K1=np.array([0.0, 0.05, 0.05]))
    q = np.stack([log["qw"], log["qx"], log["qy"], log["qz"]], axis=1)
    omega = np.stack([log["p"], log["q"], log["r"]], axis=1)
    v_r = np.stack([log["u_r"], log["v_r"], log["w_r"]], axis=1)
    t = log["t"]
    d_I = np.array([500.0, 500.0, 450.0]) / np.linalg.norm([500.0, 500.0, 450.0])
    v_c_I = np.array(r.scenario.get("scenario.current"))
    K1bar = E * g.K1

    def terms(k: int) -> tuple[np.ndarray, np.ndarray]:
        R = rot_from_quat(q[k])
        acc = water_acceleration(v_r[k], omega[k], R, v_r[k][0] - VD, g.k2, veh)
        _, _, c, c_dot = compensated_direction(R.T @ d_I, R.T @ v_c_I, v_r[k], acc, omega[k], VD, veh.M)
        return -K1bar * c, -K1bar * c_dot

    checked = 0
    largest = max(np.abs(terms(k)[1]).max() for k in range(51, len(t) - 1, 50))
    for k in range(51, len(t) - 1, 50):  # from 0.5 s: past the fast z3 transient (K3 = 40/s)
        fd = (terms(k + 1)[0] - terms(k - 1)[0]) / (t[k + 1] - t[k - 1])
        np.testing.assert_allclose(terms(k)[1], fd, atol=1e-3 * largest + 1e-10)
        checked += 1
    assert checked > 5
    assert largest > 1e-6  # the trajectory does turn


@pytest.mark.parametrize("vehicle", ["sirene_like_buoyant_0p2", "sirene_like"])
def test_slightly_buoyant_preset_arrives_with_the_option(vehicle: str) -> None:
    """The 0.2 % buoyant preset in the paper scenario arrives with the option (the paper's law passes
    it at 1.16 m, see benchmarks/bench_buoyancy.py), as the neutral vehicle does."""
    r = run_paper(vehicle, True)
    assert r.arrived and r.cpa <= 1.0
    assert r.t_arrival is not None and r.t_arrival < 760.0


def test_the_shipped_buoyant_scenario_is_the_paper_case_with_the_preset_and_the_option() -> None:
    """config/scenarios/paper_section6_buoyant_0p2.yaml: paper_section6 but for the 0.2 % buoyant
    vehicle and heave_compensation; it arrives."""
    folder = Path(__file__).resolve().parents[2] / "config" / "scenarios"
    paper = yaml.safe_load((folder / "paper_section6.yaml").read_text())
    trimmed = yaml.safe_load((folder / "paper_section6_buoyant_0p2.yaml").read_text())
    assert trimmed.pop("vehicle") == "sirene_like_buoyant_0p2" and paper.pop("vehicle") == "sirene_like"
    assert trimmed["controller"].pop("heave_compensation") is True
    assert "heave_compensation" not in paper["controller"]
    del paper["description"], trimmed["description"]
    assert trimmed == paper
    r = simulate(load_scenario("paper_section6_buoyant_0p2"))
    assert abs(r.scenario.vehicle.B / r.scenario.vehicle.W - 1.002) < 1e-12
    assert r.arrived and r.cpa <= 1.0
    assert r.t_arrival is not None and r.t_arrival < 760.0


def test_slightly_buoyant_preset_misses_by_more_than_the_radius_with_the_papers_law() -> None:
    """The same 0.2 % buoyant preset with the paper's law (W = B assumed): the steady heave through the
    water is not in d_d, and the vehicle passes the pinger at about 1.17 m, outside the 1 m radius; it
    never arrives within the time limit."""
    r = run_paper("sirene_like_buoyant_0p2", False)
    assert not r.arrived and not r.success and r.end == "time limit"
    assert r.first_pass is not None and 1.0 < r.first_pass < 1.3
    assert 1.0 < r.cpa <= r.first_pass


#: A short paper-scenario run of the 0.2 % buoyant preset (the pinger about 100 m away).
NEAR_BUOYANT = [
    "vehicle=sirene_like_buoyant_0p2",
    "scenario.target_position=[100.0,40.0,60.0]",
    "scenario.duration=200",
]


def test_the_option_end_to_end_scenario_summary_batch_sil_and_supervisor(tmp_path: Path) -> None:
    """controller.heave_compensation from the scenario reaches the law of the single run and of the
    batch (the same run, bit for bit), the summary (resolved settings and law name), the SIL
    controller's parameter file, and the supervisor's law name (the controller node's diagnostics)."""
    scn = load_scenario("paper_section6", ["controller.heave_compensation=true", *NEAR_BUOYANT])
    assert scn.gains.heave_compensation is True
    single = simulate(scn)
    resolved = single.summary()["resolved"]["controller"]
    assert resolved["heave_compensation"] is True
    assert resolved["law"] == "Section V (eqs. 11, 13), heave compensation (beyond the paper)"
    batch = simulate_scenarios([scn])
    np.testing.assert_array_equal(batch.summary[0], single.row)
    paper = simulate(load_scenario("paper_section6", NEAR_BUOYANT))
    assert paper.summary()["resolved"]["controller"]["law"] == "Section V (eqs. 11, 13)"
    assert paper.cpa != single.cpa  # the option changes the run: it was carried, not dropped
    files = write_run_files(scn, tmp_path, SilOptions("paper_section6"))
    (params,) = yaml.safe_load(files["controller"].read_text()).values()
    assert params["ros__parameters"]["heave_compensation"] is True
    sup = Supervisor(scn.array, HomingController(scn.array.model, scn.vehicle, scn.gains))
    assert sup.law_name == resolved["law"]


def test_one_percent_buoyant_arrives_with_the_option() -> None:
    """1 % of W buoyant (net 196 N up, about 0.22 m/s of heave through the water): the paper's law
    misses by metres; with the option the velocity over ground points at the pinger and it arrives."""
    r = run_paper(BUOYANT, True)
    assert r.arrived and r.cpa <= 1.0
    assert r.log["w_r"][-1] < -0.1  # heaving up through the water all the way in
    assert r.path_length <= 1.15 * r.straight_distance
