"""The plant of eq. (10) driven through the :class:`~.supervisor.Supervisor`, with sensor faults.

This is the SIL pipeline without ROS: the simulator node's stepped plant (:class:`~.plant.SteppedPlant`:
the one sensor schedule, sensor models and :class:`~.faults.FaultModel`) feeding the supervisor
the controller node runs, which checks each ping with the one ping check and robust fit, rotates
between pings, times out, falls back and declares arrival; the command is computed at every AHRS
sample and held until the next one. A Python loop (the supervisor is Python), so it runs at about
10 µs–100 µs per step: for campaigns, not for the 1000× figure.

The pings take the node's path for the scenario's ``usbl.direction_source``: TDOA (the arrivals,
:meth:`~.supervisor.Supervisor.on_arrivals`) or a stamped direction
(:meth:`~.supervisor.Supervisor.on_direction`): a commercial USBL's fix in its axes (device
``angles`` or ``position``), or the driver's fit of the arrivals (device ``arrivals``), each
delivered ``usbl.fix_latency`` after its ping and stamped with the ping time.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from auv_homing_ros.core.control import HomingController
from auv_homing_ros.settings.scenario import Scenario
from auv_homing_ros.simulation.closed_loop import array_centre
from auv_homing_ros.simulation.faults import FaultModel
from auv_homing_ros.simulation.plant import SteppedPlant, UsblFix
from auv_homing_ros.supervision.mounting import SensorMounts
from auv_homing_ros.supervision.ping_check import TdoaChecker, TdoaFit
from auv_homing_ros.supervision.supervisor import HomingState, InputOutcome, Supervisor, SupervisorParams

__all__ = ["ERROR_RANGE", "TURN_RATE", "direction_error_deg", "run_supervised"]

#: Range [m] beyond which ``direction_error_rms_deg`` is measured (nearer, the pinger moves across
#: the field of view between pings faster than any input can follow).
ERROR_RANGE = 20.0
#: Body rate [deg/s] above which a command counts as turning (``direction_error_rms_turning_deg``):
#: where a fix's latency turns into a direction error (about the rate times the latency).
TURN_RATE = 1.0


def direction_error_deg(d: np.ndarray, d_true: np.ndarray) -> float:
    """The angle [deg] between a direction ``d`` and the true direction ``d_true`` (same frame)."""
    cos = float(d @ d_true) / float(np.linalg.norm(d) * np.linalg.norm(d_true))
    return math.degrees(math.acos(min(1.0, max(-1.0, cos))))


def run_supervised(
    scn: Scenario,
    faults: FaultModel | None = None,
    params: SupervisorParams | None = None,
    seed: int = 0,
    mounts: SensorMounts | None = None,
) -> dict[str, Any]:
    """Simulate ``scn`` through the supervisor (``params``, default: the scenario's); return the summary.

    ``faults``: the scenario's (``faults`` section, ``usbl.ping_dropout``) when None. Keys:
    ``arrived`` (arrival declared), ``t_arrival_s``, ``cpa_m`` (closest approach of the array
    centre [m]) and ``t_cpa_s``, ``range_at_arrival_m``, ``states`` (seconds spent in each homing
    state), ``transitions`` (state changes, e.g. ``{"homing->safe": 1}``), ``rejected_pings``,
    ``outlier_pairs``, ``reason`` (the supervisor's last reason). Uses the scenario's sensors, time
    step and duration; ``seed`` drives the faults and the noise; ``mounts``: sensors mounted so
    (simulated and compensated alike; identity by default). Also ``direction_error_rms_deg``: the
    RMS angle between the law's direction and the true one (from the array centre) at the commands
    of ``homing`` farther than ``ERROR_RANGE`` from the pinger (the direction input's quality: noise,
    latency); ``direction_error_rms_turning_deg`` the same over the commands at a body rate above
    ``TURN_RATE`` (``turning_commands`` of them), where a fix's latency matters.
    """
    plant = SteppedPlant(scn, faults, seed=seed, mounts=mounts)
    array = scn.array
    ctl = HomingController(array.model, scn.vehicle, scn.gains)
    sup = Supervisor(
        array, ctl, params or SupervisorParams(scn.settings(*SupervisorParams.GROUPS)), mounts=mounts
    )
    fit = TdoaChecker(array, sup.params.tdoa_check)  # the driver's fit (direction source, arrivals device)

    def ping(fix: UsblFix, received: float) -> InputOutcome:
        if not sup.direction_input:
            return sup.on_arrivals(fix.stamp, fix.arrivals, received=received)
        d = fix.direction
        if fix.arrivals is not None:
            result = fit.arrivals(fix.arrivals)
            if not isinstance(result, TdoaFit):
                return InputOutcome(False, result.reason.value)
            d = result.direction
        return sup.on_direction(fix.stamp, d, received=received)

    dt = plant.cfg.dt
    ping(plant.measure(), 0.0)  # the ping the run starts from
    err2, n_err = 0.0, 0
    turn2, n_turn = 0.0, 0
    turn_rate = math.radians(TURN_RATE)
    tau, state = np.zeros(3), sup.state
    r_arr, t_arr = np.nan, None
    time_in: dict[str, float] = {}
    while True:
        t = plant.t
        due = plant.due()
        if due.dvl:
            dvl = plant.dvl()
            sup.on_dvl(t, dvl.v, dvl.v_r, dvl.covariance, dvl.covariance)
        for fix in plant.usbl(due.ping):
            ping(fix, t)
        if due.ahrs:
            imu = plant.imu()
            if imu is not None:
                sup.on_ahrs(t, imu.q, imu.omega)
            tau, state, out = sup.command(t)
            if out is not None and state == HomingState.HOMING and plant.range_m > ERROR_RANGE:
                d_true = plant.rotation().T @ (plant.truth.pinger - array_centre(plant.x, plant.truth.offset))
                e2 = direction_error_deg(out.d, d_true) ** 2
                err2 += e2
                n_err += 1
                if float(np.linalg.norm(plant.x[10:13])) > turn_rate:
                    turn2 += e2
                    n_turn += 1
        time_in[str(state)] = time_in.get(str(state), 0.0) + dt
        plant.track()
        if state == HomingState.ARRIVED:
            r_arr, t_arr = plant.range_m, t
            break
        if plant.k >= plant.cfg.n_steps:
            break
        plant.advance(tau)
    return {
        "arrived": t_arr is not None,
        "t_arrival_s": t_arr,
        "cpa_m": plant.cpa,
        "t_cpa_s": plant.t_cpa,
        "range_at_arrival_m": r_arr,
        "states": time_in,
        "transitions": dict(sup.transitions),
        "rejected_pings": sup.checker.rejected_total,
        "outlier_pairs": sup.checker.outlier_pairs,
        "reason": sup.reason,
        "direction_error_rms_deg": math.sqrt(err2 / n_err) if n_err else math.nan,
        "direction_error_rms_turning_deg": math.sqrt(turn2 / n_turn) if n_turn else math.nan,
        "turning_commands": n_turn,
        "nonfinite_commands": sup.nonfinite_commands,
    }
