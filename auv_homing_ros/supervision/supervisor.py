"""Input supervision of the homing controller: the one state machine, with an injected clock.

No wall clock, no rclpy: every call takes times in seconds. The controller node calls::

    sup = Supervisor(array, HomingController(array.model, vehicle, gains), SupervisorParams(...))
    sup.on_tdoa(stamp, tdoa, received=now, clock=t)     # Δ (M,) [s], paper pair order
    sup.on_arrivals(stamp, arrivals, received=now, clock=t)  # or arrival times (N,) [s], NaN = missing
    sup.on_direction(stamp, d, received=now, frame_id=f, clock=t)  # or a unit direction (direction_source)
    sup.on_dvl(stamp, v, v_r, v_cov=None, v_r_cov=None, received=now, clock=t)  # DVL frame [m/s]
    sup.on_ahrs(stamp, q, omega, received=now, clock=t)  # q [w, x, y, z] {B}→{I}; ω body [rad/s]
    sup.on_range(stamp, range_m, received=now, clock=t)  # optional: two-way-travel-time range [m]
    sup.verify_geometry(array, fingerprint)             # usbl/geometry: None if it matches the array
    sup.set_stalled(stalled)                            # the node's clock stopped (sim time, SIL)
    tau, state, out = sup.command(now)                  # publish tau (3,) and state on every call
    sup.diagnostics(now)                                # -> list[DiagnosticEntry] for /diagnostics

Clocks. ``stamp`` is the message's header stamp; ``clock`` (default: ``received``) the receipt time
on the stamps' clock (the node's ROS clock). ``received`` (default: ``stamp``) and ``now`` are the
node's non-stalling clock (steady time on the vehicle, sim time in SIL): every timeout is
``now − received`` of the last accepted sample (and a sample received more than ``stamp_skew``
after ``now``, the clock having gone back, is not fresh). AHRS stamps and ping stamps are assumed
to share a clock (used to look up the attitude at a ping).

Stamps: the same rule for every input (:mod:`.admission`; ``stamp_skew``, ``stamp_jump_samples``):
a stamp too far ahead of ``clock`` is rejected (``future_stamp``), a duplicate or out-of-order one
ignored (``stale_stamp``), a backward jump of a sensor's clock accepted after consistent samples
(``clock_jump``), a ping older than ``max_fix_age`` against the newest AHRS stamp refused
(``stale_fix``).

Pings. ``direction_source`` selects the law's input: ``tdoa`` (:meth:`Supervisor.on_tdoa` /
:meth:`Supervisor.on_arrivals`, checked by :mod:`.ping_check`) or ``direction`` (a stamped unit
direction, :meth:`Supervisor.on_direction`: a commercial USBL's fix in its frame, brought to the body
frame by its mounting). The other source is refused (``not_the_source``). Either way the ping's
stamp is the time of the measurement, admitted by the stamp rule above (``future_stamp``,
``stale_stamp``, ``stale_fix``); with ``latency_compensation`` (and ``between_pings: rotate``) the
direction is carried from the attitude at its stamp to the attitude now (ḋ = −S(ω) d), else from
the attitude at reception.

Mounting (:class:`~.mounting.SensorMounts`, identity by default): each sample's ``frame_id`` (when
given) must be its sensor's (else ``wrong_frame``); DVL velocities are brought to the centre of mass
with the latest body rate, the AHRS attitude and rates through its rotation, a direction through
the USBL's rotation and, with a fresh range, from the centre of mass (:mod:`.mounting`).

States (:class:`HomingState`), decided from flags and timeouts in :meth:`Supervisor.command`:

- ``waiting``: the driver's array geometry is not verified yet (``geometry_verified=False`` until
  :meth:`Supervisor.verify_geometry` matches, which leaves it at once); τ = 0. Comes before every
  other state.
- ``homing``: all inputs fresh; the configured law (Section V when ``gains.use_current``).
- ``degraded`` (WARN): DVL bottom lock lost (ground velocity stale) while water track continues —
  the law keeps using the last good current estimate, low-pass filtered in {I}
  (``v_c,I ← v_c,I + (1 − e^{−Δt/T}) (R (v − v_r) − v_c,I)``, ``T = current_filter_tau``) and
  ``v = v_r + Rᵀ v_c,I``; after ``current_hold_timeout`` without bottom lock (or without any
  estimate) the Section IV law (``use_current = False``). Also: water track lost while bottom lock
  continues (``v_r = v − Rᵀ v_c,I``). Also: the current is infeasible for the Section V law
  (:mod:`.feasibility`: ``‖v_R + v_c‖ < current_feasibility_ratio · V_d`` or its forward component
  ≤ 0; the reason starts with "current infeasible"): the Section IV law (nose at the pinger, current
  ignored), never a non-finite command.
- ``safe`` (ERROR): a ``usbl/geometry`` after the first match that differs from the array or cannot
  be read (:meth:`Supervisor.refuse_geometry`: the array is kept, until a matching one arrives),
  AHRS or TDOA stale / never received, both DVL tracks lost, a non-finite clock,
  the law returned a non-finite value, the measured input periods beyond the sampled-data bound
  (:mod:`.sampling`, with ``sampled_data_check: refuse``), or the clock stalled
  (:meth:`Supervisor.set_stalled`: no AHRS message for a wall-clock timeout while the node runs on
  sim time). **Safe output:
  τ = [0, 0, 0]** (zero surge force, zero pitch and yaw torques). Leaves by itself when the data
  returns.
- ``arrived`` (latched until :meth:`Supervisor.reset` or re-enabling): range ≤ ``arrival_radius``
  (when a fresh range is known), or overflight: once the pinger has been ahead (``d_x ≥
  overflight_arm_dx``), consecutive pings spanning at least ``overflight_time`` all show it behind
  (``d_x < overflight_dx``; a gap longer than ``tdoa_timeout`` restarts the count).
  Output τ = 0 (no surge force; the law is undefined over the pinger, so no torques either).
- ``disabled``: :meth:`Supervisor.set_enabled(False) <Supervisor.set_enabled>`; τ = 0.

With a fresh range ``r < slow_radius`` the desired speed is scaled to
``V_d' = max(slow_min_speed, V_d r / slow_radius)`` (never above V_d; the state stays ``homing``);
``slow_min_speed`` must exceed the current for the vehicle to make headway.

Validation. TDOA: :mod:`.ping_check` (whole-ping rejections and robust fit). AHRS: q and ω finite,
``|‖q‖ − 1| ≤ quat_norm_tolerance`` (then renormalised), ``|ω_i| ≤ max_rate``. DVL: 3 finite
components, each ``≤ max_dvl_speed`` in magnitude (so one corrupt sample cannot poison the current
filter); a covariance (3×3 or 9 row-major, linear block) marks the sample invalid when its first
diagonal element is < 0 (REP-145 practice: ``cov[0] = −1`` means "no data") or it holds NaN; an
all-zero covariance ("unknown") is accepted. Range: finite and ≥ 0. Stamps: finite, and the rule
above. Every refused sample is counted per input and reason; the ``on_*`` methods return an
:class:`InputOutcome` (accepted with reason ``clock_jump`` when it ends a backward jump).

Diagnostics (:meth:`Supervisor.diagnostics`): entries ``homing`` (OK in homing/arrived/disabled,
WARN degraded/waiting, ERROR safe; the message says why), ``tdoa``, ``ahrs``, ``dvl_ground``, ``dvl_water``,
``range`` (stale: ERROR for tdoa/ahrs, WARN otherwise; last sample rejected: WARN with the reason),
``sampling`` (:mod:`.sampling`) and ``arrival``; values are strings (counters, ages, fit quality), as
in ``diagnostic_msgs/KeyValue``.
"""

from __future__ import annotations

import enum
import math
from collections import Counter
from typing import Any

import numpy as np

from auv_homing_ros.core.control import ControlGains, ControlOutput, HomingController, law_name
from auv_homing_ros.core.geometry import rot_from_quat
from auv_homing_ros.core.usbl import UsblArray
from auv_homing_ros.settings.registry import group_settings
from auv_homing_ros.settings.values import SettingValues
from auv_homing_ros.supervision.admission import (
    InputOutcome,
    InputStream,
    covariance_problem,
    finite_vector,
    last_refusal,
    receipt_clock,
)
from auv_homing_ros.supervision.attitude import AttitudeHistory, DirectionHold
from auv_homing_ros.supervision.diagnostics import DiagnosticEntry, DiagnosticLevel
from auv_homing_ros.supervision.feasibility import CurrentFeasibility, current_feasibility
from auv_homing_ros.supervision.mounting import Mount, SensorMounts
from auv_homing_ros.supervision.ping_check import TdoaChecker, TdoaCheckParams, TdoaFit, TdoaRejection
from auv_homing_ros.supervision.sampling import SamplingMonitor

__all__ = [
    "GEOMETRY_REASON",
    "STALL_REASON",
    "WAITING_REASON",
    "HomingState",
    "InputOutcome",
    "Supervisor",
    "SupervisorParams",
]


class HomingState(enum.StrEnum):
    """The homing state the controller publishes (``controller/state``)."""

    WAITING = "waiting"
    HOMING = "homing"
    DEGRADED = "degraded"
    SAFE = "safe"
    ARRIVED = "arrived"
    DISABLED = "disabled"


#: Why the state is ``waiting``.
WAITING_REASON = "usbl/geometry not verified yet: zero wrench"
#: Why the state is ``safe`` after a mismatching ``usbl/geometry`` (the problem follows).
GEOMETRY_REASON = "usbl/geometry differs from the verified array (kept; zero wrench until it matches again)"
#: Why the state is ``safe`` while the clock is stalled.
STALL_REASON = "no AHRS message within stall_timeout (simulator or /clock stopped)"

#: The level of each state on ``/diagnostics`` (entry ``homing``).
STATE_LEVEL = {
    HomingState.WAITING: DiagnosticLevel.WARN,
    HomingState.HOMING: DiagnosticLevel.OK,
    HomingState.ARRIVED: DiagnosticLevel.OK,
    HomingState.DISABLED: DiagnosticLevel.OK,
    HomingState.DEGRADED: DiagnosticLevel.WARN,
    HomingState.SAFE: DiagnosticLevel.ERROR,
}


class SupervisorParams(SettingValues):
    """Timeouts [s], filter, validation, arrival and ping-check settings, by name (``p.tdoa_timeout``).

    The registry's groups ``supervision`` and ``ping_check`` (``settings/catalogue_controller.py``).
    """

    GROUPS = ("supervision", "ping_check")

    @property
    def tdoa_check(self) -> TdoaCheckParams:
        """The ping-check settings as :class:`~.ping_check.TdoaCheckParams`."""
        return TdoaCheckParams({s.name: getattr(self, s.name) for s in group_settings("ping_check")})


class Supervisor:
    """Validates and times the controller's inputs and decides what to command (see module docstring)."""

    def __init__(
        self,
        array: UsblArray,
        controller: HomingController,
        params: SupervisorParams | None = None,
        enabled: bool = True,
        geometry_verified: bool = True,
        mounts: SensorMounts | None = None,
    ) -> None:
        """Bind the supervisor to an array and a controller.

        ``array``: the USBL geometry the TDOAs refer to; ``controller``: the law (its gains are the
        nominal ones); ``params``: validated here (raises :class:`~auv_homing_ros.errors.ConfigError`);
        ``geometry_verified``: False to wait (state ``waiting``) for :meth:`set_geometry_verified`;
        ``mounts``: the sensors' frames and mountings (identity, frames unchecked, by default).
        """
        self.params = (params or SupervisorParams()).validated()
        p = self.params
        self.array = array
        self.controller = controller
        self.gains: ControlGains = controller.gains
        self.checker = TdoaChecker(array, p.tdoa_check)
        self.hold = DirectionHold(array.H_R, array.sound_speed, rotate=p.between_pings == "rotate")
        self.history = AttitudeHistory(maxlen=4096)
        self.mounts = mounts or SensorMounts()
        self.direction_input = p.direction_source == "direction"
        stamps = {"skew": p.stamp_skew, "jump_samples": p.stamp_jump_samples}
        ping_name = "direction" if self.direction_input else "tdoa"
        self.tdoa_in = InputStream(ping_name, p.tdoa_timeout, max_age=p.max_fix_age, **stamps)
        self.ahrs_in = InputStream("ahrs", p.ahrs_timeout, **stamps)
        self.ground_in = InputStream("dvl_ground", p.dvl_ground_timeout, **stamps)
        self.water_in = InputStream("dvl_water", p.dvl_water_timeout, **stamps)
        self.range_in = InputStream("range", p.range_timeout, **stamps)
        self.enabled = enabled
        self.geometry_verified = bool(geometry_verified)
        """The driver's array geometry matched ``array`` once (else the state is ``waiting``)."""
        self.geometry_mismatch: str | None = None
        """Why the latest ``usbl/geometry`` after the first match differs (then the state is ``safe``)."""
        self.geometry_refusals = 0
        self.stalled = False
        """The node's clock stalled (see :meth:`set_stalled`)."""
        if not self.geometry_verified:
            self.state, self.reason = HomingState.WAITING, WAITING_REASON
        else:
            self.state = HomingState.DISABLED if not enabled else HomingState.SAFE
            self.reason = "no data yet"
        self.state_since: float | None = None
        self.transitions: Counter[str] = Counter()
        self.commands = 0
        self.nonfinite_commands = 0
        self.last_fit: TdoaFit | None = None
        self.sampling = SamplingMonitor()
        """The measured AHRS and DVL periods against the sampled-data bound (the node sets its
        ``control_period``)."""
        self._clear_data()

    # ---------------------------------------------------------------------------------------------
    # State that depends on data

    def _clear_data(self) -> None:
        self.R: np.ndarray | None = None
        self.omega: np.ndarray | None = None
        self.v: np.ndarray | None = None
        self.v_r: np.ndarray | None = None
        self.range_m: float | None = None
        self.current_I: np.ndarray | None = None
        """Low-pass filtered current estimate in {I} [m/s] (None before the first one)."""
        self._current_updated: float | None = None
        self.arrival_reason: str | None = None
        self.overflight_armed = False
        self.behind_since: float | None = None
        """Reception time of the first of the consecutive pings showing the pinger behind [s]."""
        self.behind_last = 0.0
        """Reception time of the latest of them [s]."""
        self.hold.clear()
        self.history.clear()
        self.feasibility: CurrentFeasibility | None = None
        """The last verdict on the current (None before the Section V law had one to judge)."""
        self.sampling.clear()

    def reset(self) -> None:
        """Forget every sample, stamp, estimate and the arrival latch (e.g. after a sim restart)."""
        for s in self._streams():
            s.reset()
        self._clear_data()

    def set_enabled(self, enabled: bool) -> None:
        """Enable or disable homing. Re-enabling clears the arrival latch and the overflight arming."""
        if enabled and not self.enabled:
            self.arrival_reason = None
            self.overflight_armed = False
            self.behind_since = None
        self.enabled = bool(enabled)

    def set_geometry_verified(self) -> None:
        """The driver's array geometry matches this supervisor's array: leave ``waiting`` now.

        For ``safe`` (or ``disabled``) until the next command decides, so that the state word says the
        controller is ready before any sample arrives.
        """
        self.geometry_verified = True
        if self.state == HomingState.WAITING:
            state = HomingState.SAFE if self.enabled else HomingState.DISABLED
            self.transitions[f"{self.state.value}->{state.value}"] += 1
            self.state, self.reason = state, "usbl/geometry verified; no command yet"

    def verify_geometry(self, theirs: UsblArray, fingerprint: str) -> str | None:
        """Compare the driver's geometry (and the fingerprint it announced) with this array.

        None when they match (the supervisor leaves ``waiting``, or ``safe`` after a mismatch), else
        what differs, in words (and :meth:`refuse_geometry` with it).
        """
        own = self.array
        if fingerprint == own.fingerprint() and theirs.fingerprint() == fingerprint:
            self.set_geometry_verified()
            self.geometry_mismatch = None
            return None
        problem = (
            f"driver: {theirs.n_receivers} receivers, Vp {theirs.sound_speed:g} m/s, offset "
            f"{theirs.offset.tolist()}, fingerprint {fingerprint}; controller: {own.n_receivers} receivers, "
            f"Vp {own.sound_speed:g} m/s, offset {own.offset.tolist()}, fingerprint {own.fingerprint()}"
        )
        self.refuse_geometry(problem)
        return problem

    def refuse_geometry(self, problem: str) -> None:
        """A ``usbl/geometry`` that differs from this array or cannot be read (``problem``: why).

        Before the first match nothing changes (the node refuses to start); after it, the array stays
        the verified one and the state is ``safe`` until a matching geometry arrives.
        """
        if self.geometry_verified:
            self.geometry_mismatch = problem
            self.geometry_refusals += 1

    def set_stalled(self, stalled: bool) -> None:
        """The node's clock stalled (True: ``safe``, τ = 0) or runs again (False).

        Under sim time the supervisor's clock stops with the simulator, so its own timeouts never
        expire; the node measures the stall on a wall clock and says so here.
        """
        self.stalled = bool(stalled)

    @property
    def law_name(self) -> str:
        """The nominal law, in words (:func:`~auv_homing_ros.core.control.law_name`)."""
        return law_name(self.gains)

    def warm_up(self) -> None:
        """Evaluate the ping check and the law once, so that numba compiles (or loads its cache) first."""
        self.checker.warm_up()
        e1 = np.array([1.0, 0.0, 0.0])
        v = e1 * self.gains.desired_speed
        self.controller.compute(self.array.tdoa_from_direction(e1), v, v, np.zeros(3), np.eye(3))

    def _streams(self) -> tuple[InputStream, ...]:
        return (self.tdoa_in, self.ahrs_in, self.ground_in, self.water_in, self.range_in)

    # ---------------------------------------------------------------------------------------------
    # Inputs

    def on_tdoa(
        self, stamp: float, tdoa: Any, received: float | None = None, clock: float | None = None
    ) -> InputOutcome:
        """One TDOA vector Δ (M,) [s] in the paper's pair order, stamped ``stamp`` [s]."""
        bad = self._not_the_source(False) or self._admit_ping(stamp, received, clock)
        return bad if bad is not None else self._ping(stamp, self.checker.tdoa(tdoa), received)

    def on_arrivals(
        self, stamp: float, arrivals: Any, received: float | None = None, clock: float | None = None
    ) -> InputOutcome:
        """One ping as arrival times (N,) [s], NaN for a hydrophone that did not detect it."""
        bad = self._not_the_source(False) or self._admit_ping(stamp, received, clock)
        return bad if bad is not None else self._ping(stamp, self.checker.arrivals(arrivals), received)

    def on_direction(
        self,
        stamp: float,
        d: Any,
        received: float | None = None,
        frame_id: str | None = None,
        clock: float | None = None,
    ) -> InputOutcome:
        """One fix: a unit direction (3,) to the pinger in the USBL's frame, stamped at the measurement [s].

        Brought to the body frame by the USBL's mounting (and, with a fresh range, taken from the
        centre of mass); ``|‖d‖ − 1|`` must be within ``tdoa_norm_tolerance`` (then renormalised).
        """
        stream = self.tdoa_in
        bad = self._not_the_source(True) or self._frame(stream, self.mounts.usbl, frame_id, "usbl")
        bad = bad or self._admit_ping(stamp, received, clock)
        if bad is not None:
            return bad
        da = finite_vector(d, 3)
        if da is None:
            return stream.reject("invalid_direction", "direction is not 3 finite numbers")
        norm = float(np.linalg.norm(da))
        if not abs(norm - 1.0) <= self.params.tdoa_norm_tolerance:
            return stream.reject(
                "non_unit_direction",
                f"‖d‖ = {norm:.4g}, more than tdoa_norm_tolerance {self.params.tdoa_norm_tolerance:g} from 1",
            )
        mount = self.mounts.usbl
        d_body = mount.vector_to_body(da / norm)
        rx = float(stamp) if received is None else float(received)
        if np.any(mount.r) and self.range_m is not None and self.range_in.fresh(rx):
            d_body = mount.direction_from_centre(d_body, self.range_m)
        return self._accept_ping(stamp, d_body, received)

    def _admit_ping(self, stamp: Any, received: float | None, clock: float | None) -> InputOutcome | None:
        """The stamp rule for a ping of either source, its age against the newest AHRS stamp included."""
        return self.tdoa_in.admit(stamp, receipt_clock(stamp, received, clock), self.ahrs_in.last_stamp)

    def _not_the_source(self, direction: bool) -> InputOutcome | None:
        """The refusal of a ping from the source the law does not use (``direction_source``), else None."""
        if direction == self.direction_input:
            return None
        what = "direction" if direction else "TDOA"
        return self.tdoa_in.reject(
            "not_the_source", f"a {what} ping while direction_source is {self.params.direction_source!r}"
        )

    def _frame(
        self, stream: InputStream, mount: Mount, frame_id: str | None, sensor: str
    ) -> InputOutcome | None:
        """The (counted) refusal of a sample in another frame than its sensor's, else None."""
        problem = mount.frame_problem(frame_id)
        if problem is None:
            return None
        return stream.reject(
            "wrong_frame",
            f"{problem}: declare the {sensor} mounting ({sensor}_frame_id, {sensor}_mount_rpy_deg"
            + (f", {sensor}_lever_arm)" if sensor != "ahrs" else ")"),
        )

    def _ping(self, stamp: float, fit: TdoaFit | TdoaRejection, received: float | None) -> InputOutcome:
        if isinstance(fit, TdoaRejection):
            return self.tdoa_in.reject(fit.reason.value, fit.detail)
        return self._accept_ping(stamp, fit.direction, received, fit)

    def _accept_ping(
        self, stamp: float, direction: np.ndarray, received: float | None, fit: TdoaFit | None = None
    ) -> InputOutcome:
        """A checked ping's body-frame unit direction (admitted): attitude at the ping, overflight."""
        rx = float(stamp) if received is None else float(received)
        R_ping = (
            self.history.rotation_at(float(stamp), self.params.attitude_max_gap)
            if self.params.latency_compensation
            else None
        )
        if R_ping is None:
            R_ping = self.R  # attitude at reception (None before the first AHRS sample: held)
        self.hold.set_ping(direction, R_ping)
        if fit is not None:
            self.last_fit = fit
        d_x = float(direction[0])
        p = self.params
        if not self.tdoa_in.fresh(rx):
            self.behind_since = None  # "behind for a while" needs pings without a gap
        if d_x >= p.overflight_arm_dx:
            self.overflight_armed = True
        if self.overflight_armed and d_x < p.overflight_dx:
            if self.behind_since is None:
                self.behind_since = rx
            self.behind_last = rx
        else:
            self.behind_since = None
        return self.tdoa_in.accept(stamp, rx)

    def on_ahrs(
        self,
        stamp: float,
        q: Any,
        omega: Any,
        received: float | None = None,
        frame_id: str | None = None,
        clock: float | None = None,
    ) -> InputOutcome:
        """Attitude ``q`` = [w, x, y, z] (Hamilton, {S}→{I} NED/FRD) and rates ω (3,) [rad/s] of the AHRS.

        {S} is the AHRS's frame (the body frame unless a mounting is declared).
        """
        bad = self._frame(self.ahrs_in, self.mounts.ahrs, frame_id, "ahrs")
        bad = bad or self.ahrs_in.admit(stamp, receipt_clock(stamp, received, clock))
        if bad is not None:
            return bad
        qa = finite_vector(q, 4)
        if qa is None:
            return self.ahrs_in.reject("invalid_quaternion", "quaternion is not 4 finite numbers")
        with np.errstate(over="ignore"):
            norm = float(np.linalg.norm(qa))
        if abs(norm - 1.0) > self.params.quat_norm_tolerance:
            return self.ahrs_in.reject(
                "non_unit_quaternion",
                f"‖q‖ = {norm:.4g}, more than {self.params.quat_norm_tolerance:g} from 1",
            )
        wa = finite_vector(omega, 3)
        if wa is None:
            return self.ahrs_in.reject("invalid_rate", "angular rate is not 3 finite numbers")
        mount = self.mounts.ahrs
        if not mount.is_identity:
            wa = mount.vector_to_body(wa)
        if not float(np.max(np.abs(wa))) <= self.params.max_rate:
            return self.ahrs_in.reject(
                "implausible_rate", f"a rate component exceeds {self.params.max_rate:g} rad/s"
            )
        qa = qa / norm if mount.is_identity else mount.attitude_to_body(qa / norm)
        out = self.ahrs_in.accept(stamp, float(stamp) if received is None else float(received))
        if out.reason == "clock_jump":
            self.history.clear()  # its stamps are on the clock before the jump
        self.R = rot_from_quat(qa)
        self.omega = wa
        self.history.add(float(stamp), qa)
        self.sampling.ahrs.add(float(stamp))
        return out

    def on_dvl(
        self,
        stamp: float,
        v: Any,
        v_r: Any,
        v_cov: Any = None,
        v_r_cov: Any = None,
        received: float | None = None,
        frame_id: str | None = None,
        clock: float | None = None,
    ) -> tuple[InputOutcome | None, InputOutcome | None]:
        """A DVL sample: ``v`` over ground and ``v_r`` through water, DVL frame [m/s] (None: absent).

        Returns the outcomes (ground, water); None for an absent part. See :meth:`on_dvl_ground`.
        """
        g = None if v is None else self.on_dvl_ground(stamp, v, v_cov, received, frame_id, clock)
        w = None if v_r is None else self.on_dvl_water(stamp, v_r, v_r_cov, received, frame_id, clock)
        return g, w

    def on_dvl_ground(
        self,
        stamp: float,
        v: Any,
        cov: Any = None,
        received: float | None = None,
        frame_id: str | None = None,
        clock: float | None = None,
    ) -> InputOutcome:
        """Velocity over ground (bottom track) ``v`` (3,) in the DVL's frame [m/s], optional 3×3 covariance.

        The DVL's frame is the body frame FRD at the centre of mass unless a mounting is declared.
        """
        out = self._dvl(self.ground_in, stamp, v, cov, received, frame_id, clock)
        if out.accepted:
            self.v = self._at_centre(v)
            self._update_current(float(stamp) if received is None else float(received))
        return out

    def on_dvl_water(
        self,
        stamp: float,
        v_r: Any,
        cov: Any = None,
        received: float | None = None,
        frame_id: str | None = None,
        clock: float | None = None,
    ) -> InputOutcome:
        """Velocity through water (water track) ``v_r`` (3,) in the DVL's frame [m/s], optional covariance."""
        out = self._dvl(self.water_in, stamp, v_r, cov, received, frame_id, clock)
        if out.accepted:
            self.v_r = self._at_centre(v_r)
            self.sampling.dvl.add(float(stamp))
            self._update_current(float(stamp) if received is None else float(received))
        return out

    def _at_centre(self, v: Any) -> np.ndarray:
        """An accepted DVL velocity at the centre of mass, with the latest body rate (0 before any)."""
        va = finite_vector(v, 3)
        assert va is not None  # accepted samples are 3 finite numbers
        mount = self.mounts.dvl
        if mount.is_identity:
            return va
        return mount.velocity_to_body(va, np.zeros(3) if self.omega is None else self.omega)

    def _dvl(
        self,
        stream: InputStream,
        stamp: float,
        v: Any,
        cov: Any,
        received: float | None,
        frame_id: str | None,
        clock: float | None,
    ) -> InputOutcome:
        bad = self._frame(stream, self.mounts.dvl, frame_id, "dvl")
        bad = bad or stream.admit(stamp, receipt_clock(stamp, received, clock))
        if bad is not None:
            return bad
        va = finite_vector(v, 3)
        if va is None:
            return stream.reject("invalid_velocity", "velocity is not 3 finite numbers")
        if not float(np.max(np.abs(va))) <= self.params.max_dvl_speed:
            return stream.reject(
                "implausible_velocity", f"a velocity component exceeds {self.params.max_dvl_speed:g} m/s"
            )
        problem = covariance_problem(cov)
        if problem is not None:
            return stream.reject("invalid_covariance", problem)
        return stream.accept(stamp, float(stamp) if received is None else float(received))

    def _update_current(self, t: float) -> None:
        """Low-pass the current R (v − v_r) in {I} when both tracks and the attitude are fresh."""
        if not (self.ground_in.fresh(t) and self.water_in.fresh(t) and self.ahrs_in.fresh(t)):
            return
        assert self.v is not None and self.v_r is not None and self.R is not None
        meas = self.R @ (self.v - self.v_r)
        if not np.isfinite(meas).all():  # pragma: no cover - inputs are bounded by validation
            return
        if self.current_I is None or self._current_updated is None:
            self.current_I = meas
        else:
            dt = max(0.0, t - self._current_updated)
            alpha = 1.0 - math.exp(-dt / self.params.current_filter_tau)
            self.current_I = self.current_I + alpha * (meas - self.current_I)
        self._current_updated = t

    def on_range(
        self, stamp: float, range_m: Any, received: float | None = None, clock: float | None = None
    ) -> InputOutcome:
        """Range array → pinger [m] (optional input, e.g. a transponder's two-way travel time)."""
        bad = self.range_in.admit(stamp, receipt_clock(stamp, received, clock))
        if bad is not None:
            return bad
        r = finite_vector(range_m, 1)
        if r is None or r[0] < 0.0:
            return self.range_in.reject("invalid_range", "range is not a finite number ≥ 0")
        self.range_m = float(r[0])
        return self.range_in.accept(stamp, float(stamp) if received is None else float(received))

    # ---------------------------------------------------------------------------------------------
    # Command

    def _finish(
        self, now: float, state: HomingState, reason: str, out: ControlOutput | None
    ) -> tuple[np.ndarray, HomingState, ControlOutput | None]:
        if state != self.state:
            self.transitions[f"{self.state.value}->{state.value}"] += 1
            self.state = state
            self.state_since = now if math.isfinite(now) else None
        self.reason = reason
        self.commands += 1
        tau = np.zeros(3) if out is None else np.asarray(out.tau, dtype=float).copy()
        return tau, state, out

    def command(self, now: float) -> tuple[np.ndarray, HomingState, ControlOutput | None]:
        """The command at time ``now`` [s]: ``(tau, state, out)``.

        ``tau`` (3,) = [τ_u N, τ_q N·m, τ_r N·m], always finite (zeros outside ``homing``/``degraded``);
        ``out`` the law's :class:`~auv_homing_ros.core.control.ControlOutput`, or None when zeros.
        """
        SAFE = HomingState.SAFE
        try:
            now = float(now)
        except (TypeError, ValueError):
            now = math.nan
        if not self.geometry_verified:
            return self._finish(now, HomingState.WAITING, WAITING_REASON, None)
        if self.geometry_mismatch is not None:
            why = f"{GEOMETRY_REASON}: {self.geometry_mismatch}"
            return self._finish(now, SAFE, why, None)
        if not math.isfinite(now):
            return self._finish(now, SAFE, "clock is not finite", None)
        if self.stalled:
            return self._finish(now, SAFE, STALL_REASON, None)
        if not self.enabled:
            return self._finish(now, HomingState.DISABLED, "disabled", None)
        if self.arrival_reason is not None:
            return self._finish(now, HomingState.ARRIVED, self.arrival_reason, None)
        p = self.params
        for stream in (self.ahrs_in, self.tdoa_in):
            if not stream.fresh(now):
                what = "no sample yet" if stream.last_received is None else f"age {stream.age(now):.2f} s"
                why = f"{stream.name} stale ({what} > {stream.timeout:g} s){last_refusal(stream)}"
                return self._finish(now, SAFE, why, None)
        R, omega = self.R, self.omega
        assert R is not None and omega is not None

        # Arrival.
        range_fresh = self.range_m is not None and self.range_in.fresh(now)
        if range_fresh and self.range_m is not None and self.range_m <= p.arrival_radius:
            self.arrival_reason = f"arrived: range {self.range_m:.2f} m ≤ {p.arrival_radius:g} m"
            return self._finish(now, HomingState.ARRIVED, self.arrival_reason, None)
        behind_for = -1.0 if self.behind_since is None else self.behind_last - self.behind_since
        if p.overflight_detection and behind_for >= p.overflight_time:
            self.arrival_reason = (
                f"arrived: overflight (pinger behind, d_x < {p.overflight_dx:g}, in every ping for "
                f"{behind_for:.1f} s ≥ {p.overflight_time:g} s)"
            )
            return self._finish(now, HomingState.ARRIVED, self.arrival_reason, None)

        # The sampled-data bound with the measured periods (supervision/sampling.py).
        sampling = self.sampling.problem(self.gains)
        if sampling is not None and p.sampled_data_check == "refuse":
            return self._finish(now, SAFE, f"sampled-data bound: {sampling}", None)

        # Velocities and the law to use.
        gains = self.gains
        notes: list[str] = [] if sampling is None else [f"beyond the sampled-data bound (warn): {sampling}"]
        ground, water = self.ground_in.fresh(now), self.water_in.fresh(now)
        degraded = False  # a DVL track lost and replaced by an estimate (the notes say how)
        if ground and water:
            v, v_r = self.v, self.v_r
        elif water:
            v_r = self.v_r
            lost = self.ground_in.age(now)
            degraded = gains.use_current  # the Section IV law ignores v: nothing is missing
            if not gains.use_current:
                v = v_r
            elif self.current_I is not None and lost <= p.current_hold_timeout:
                v = v_r + R.T @ self.current_I
                notes.append(
                    f"DVL bottom lock lost {lost:.1f} s: current from the filtered estimate "
                    f"{np.array2string(self.current_I, precision=2)} m/s (NED)"
                )
            else:
                gains = gains._replace(use_current=False)
                v = v_r
                why = "no current estimate" if self.current_I is None else f"> {p.current_hold_timeout:g} s"
                notes.append(f"DVL bottom lock lost ({why}): Section IV law, current ignored")
        elif ground and self.current_I is not None:
            degraded = True
            v = self.v
            assert v is not None
            v_r = v - R.T @ self.current_I
            notes.append("DVL water track lost: v_r from ground velocity minus the current estimate")
        else:
            return self._finish(
                now, SAFE, "DVL stale: no velocity through water (nor over ground + current)", None
            )
        assert v is not None and v_r is not None

        if range_fresh and self.range_m is not None and self.range_m < p.slow_radius:
            Vd = max(p.slow_min_speed, gains.desired_speed * self.range_m / p.slow_radius)
            if Vd < gains.desired_speed:
                gains = gains._replace(desired_speed=Vd)
                notes.append(
                    f"slowing down: range {self.range_m:.1f} m < {p.slow_radius:g} m, V_d = {Vd:.2f} m/s"
                )

        if gains.use_current:
            was = self.feasibility is None or self.feasibility.feasible
            self.feasibility = f = current_feasibility(
                v - v_r, gains.desired_speed, p.current_feasibility_ratio, was
            )
            if not f.feasible:
                gains = gains._replace(use_current=False)
                degraded = True
                notes.append(f.reason())

        tdoa = self.hold.tdoa(R)
        assert tdoa is not None  # a fresh TDOA stream has a ping
        ctl = self.controller
        if gains.desired_speed != self.gains.desired_speed or gains.use_current != self.gains.use_current:
            ctl = HomingController(ctl.usbl, ctl.vehicle, gains)
        try:
            out = ctl.compute(tdoa, v, v_r, omega, R)
        except (ValueError, TypeError, ArithmeticError) as exc:  # pragma: no cover - defensive
            self.nonfinite_commands += 1
            return self._finish(now, SAFE, f"the law failed: {exc}", None)
        if not np.isfinite(out.tau).all():
            self.nonfinite_commands += 1
            return self._finish(now, SAFE, "the law returned a non-finite command", None)
        state = HomingState.DEGRADED if degraded else HomingState.HOMING
        return self._finish(now, state, "; ".join(notes) or "homing", out)

    # ---------------------------------------------------------------------------------------------
    # Diagnostics

    def diagnostics(self, now: float) -> list[DiagnosticEntry]:
        """``/diagnostics`` entries (plain data): the homing state, each input, the TDOA fit, arrival."""
        level = STATE_LEVEL[self.state]
        since = "-" if self.state_since is None else f"{self.state_since:.3f}"
        entries = [
            DiagnosticEntry(
                "homing",
                level,
                f"{self.state.value}: {self.reason}",
                {
                    "state": self.state.value,
                    "since_s": since,
                    "commands": str(self.commands),
                    "nonfinite_commands": str(self.nonfinite_commands),
                    "geometry": "waiting"
                    if not self.geometry_verified
                    else "mismatch"
                    if self.geometry_mismatch is not None
                    else "verified",
                    "geometry_refused": str(self.geometry_refusals),
                    "stalled": str(self.stalled),
                    "direction_source": str(self.params.direction_source),
                    **(self.feasibility.values() if self.feasibility is not None else {}),
                    **{f"transitions_{k}": str(v) for k, v in sorted(self.transitions.items())},
                },
            )
        ]
        critical = {self.tdoa_in.name: DiagnosticLevel.ERROR, "ahrs": DiagnosticLevel.ERROR}
        for s in self._streams():
            vals = s.values(now)
            if s is self.tdoa_in:
                vals.update({f"fit_{k}": str(v) for k, v in self.checker.counters().items()})
                if self.last_fit is not None:
                    vals["fit_residual_rms_us"] = f"{self.last_fit.residual_rms * 1e6:.2f}"
                    vals["fit_pairs_used"] = str(self.last_fit.n_pairs_used)
                    vals["fit_direction_norm"] = f"{self.last_fit.direction_norm:.4f}"
            if s is self.ground_in and self.current_I is not None:
                vals["current_estimate_ned"] = np.array2string(self.current_I, precision=3)
            entries.append(self._stream_entry(s, now, critical.get(s.name, DiagnosticLevel.WARN), vals))
        entries.append(self.sampling.entry(self.gains, self.params.sampled_data_check))
        arrival = (
            self.arrival_reason
            if self.arrival_reason is not None
            else "overflight detection armed"
            if self.overflight_armed
            else "overflight detection not armed (pinger not yet seen ahead)"
        )
        entries.append(
            DiagnosticEntry(
                "arrival",
                DiagnosticLevel.OK,
                arrival,
                {"armed": str(self.overflight_armed), "behind_since_s": str(self.behind_since)},
            )
        )
        return entries

    def _stream_entry(
        self, s: InputStream, now: float, stale_level: DiagnosticLevel, vals: dict[str, str]
    ) -> DiagnosticEntry:
        if s is self.range_in and s.last_received is None:
            return DiagnosticEntry(s.name, DiagnosticLevel.OK, "no range received (optional input)", vals)
        if not s.fresh(now):
            what = "never received" if s.last_received is None else f"stale: age {s.age(now):.2f} s"
            if s is self.ground_in:
                what += " (bottom lock lost)"
            message = f"{what} > timeout {s.timeout:g} s{last_refusal(s)}"
            return DiagnosticEntry(s.name, stale_level, message, vals)
        last = s.last_outcome
        if last is not None and not last.accepted:
            return DiagnosticEntry(
                s.name, DiagnosticLevel.WARN, f"last sample rejected ({last.reason}): {last.detail}", vals
            )
        return DiagnosticEntry(s.name, DiagnosticLevel.OK, "ok", vals)
