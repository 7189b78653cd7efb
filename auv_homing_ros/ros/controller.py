"""controller: the homing law on every AHRS sample → ``controller/wrench``.

Inputs (sensor-data QoS): ``usbl/tdoa`` (Δ, paper pair order), ``dvl/velocity`` (v over ground),
``dvl/water_velocity`` (v_r through water), ``ahrs/imu`` (attitude, ω); ``usbl/geometry``
(latched) from the driver. On every AHRS sample (or every ``1/control_rate`` seconds of AHRS stamps
when ``control_rate`` > 0) the node evaluates the law of ``core/control.py`` once with the latest
TDOA and DVL values and publishes the wrench stamped with the AHRS sample's stamp.

Output: ``controller/wrench`` (force.x = τ_u, torque.y = τ_q, torque.z = τ_r), ``controller/state``
(latched word: ``waiting``, ``homing``, ``disabled``), ``/diagnostics``. While not homing the wrench
is all zeros. Service ``~/enable`` (std_srvs/SetBool) enables and disables homing.

The node refuses to start (exit status 2) when the driver's ``usbl/geometry`` differs from its own
array (fingerprint of receivers, offset, sound speed and pair order): a silently wrong direction is
worse than no command.
"""

from __future__ import annotations

import sys
import time
from collections import Counter
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from geometry_msgs.msg import TwistWithCovarianceStamped, WrenchStamped
from rclpy.node import Node
from sensor_msgs.msg import Imu
from std_msgs.msg import Float64MultiArray, String
from std_srvs.srv import SetBool

from auv_homing_ros.core.control import ControlGains, HomingController
from auv_homing_ros.core.geometry import quat_normalize, rot_from_quat
from auv_homing_ros.core.usbl import UsblArray
from auv_homing_ros.core.usbl_input import (
    Rejection,
    RejectReason,
    load_array_file,
    resolve_array_file,
    validate_tdoa,
)
from auv_homing_ros.core.vehicle import VehicleParams, load_vehicle
from auv_homing_ros.errors import ConfigError
from auv_homing_ros.ros import conversions as conv
from auv_homing_ros.ros.params import (
    LATCHED_QOS,
    RELIABLE_QOS,
    SENSOR_QOS,
    STATE_QOS,
    DiagnosticsReporter,
    ParamSpec,
    StatusReport,
    declare_parameters,
    frame_convention_spec,
    package_share_path,
    parameter_error,
    run_node,
)

__all__ = ["PARAMETERS", "HomingControllerNode", "main"]


def _k1_problem(value: Any) -> str | None:
    return None if value[1] > 0.0 and value[2] > 0.0 else "K1[1] and K1[2] (k12, k13) must be > 0"


def _positive(value: Any) -> str | None:
    if isinstance(value, list | tuple):
        return None if all(x > 0.0 for x in value) else "every element must be > 0"
    return None if value > 0.0 else "must be > 0"


#: Every parameter of the node (documented again in config/controller.yaml).
PARAMETERS: tuple[ParamSpec, ...] = (
    ParamSpec(
        "array",
        "semi_spherical_17",
        "hydrophone array, as the driver's: a preset name under config/arrays or the path of a YAML "
        "file with keys receivers (N x 3, body FRD) [m] and offset (3) [m]",
        read_only=True,
    ),
    ParamSpec(
        "sound_speed", 1500.0, "speed of sound in water, Vp [m/s]", min=1300.0, max=1700.0, read_only=True
    ),
    ParamSpec(
        "vehicle",
        "sirene_like",
        "vehicle model (masses, inertias, damping, buoyancy, limits): a preset name under config/vehicles "
        "or the path of a YAML file",
        read_only=True,
    ),
    ParamSpec("desired_speed", 2.0, "V_d, desired surge speed through the water [m/s]", min=0.01, max=20.0),
    ParamSpec(
        "K1",
        [0.0, 1.0e-4, 1.0e-4],
        "diag(K1) = [k11, k12, k13], direction gain [1/s]; k11 is unused by the law, k12, k13 > 0",
        min=0.0,
        length=3,
        check=_k1_problem,
    ),
    ParamSpec("k2", 0.025, "k2, surge speed error gain [1/s]", min=0.0, max=100.0, check=_positive),
    ParamSpec(
        "K3",
        [40.0, 40.0],
        "diag(K3) = [k31, k32], pitch and yaw rate error gains [1/s]",
        length=2,
        check=_positive,
    ),
    ParamSpec(
        "use_current",
        True,
        "true: Section V law with the current v_c = v - v_r from the two DVL velocities; false: Section "
        "IV law, current ignored [bool]",
    ),
    ParamSpec("saturate", False, "clip the command to the vehicle's actuator limits [bool]"),
    ParamSpec(
        "control_rate",
        0.0,
        "0: a command on every AHRS sample; > 0: at most this many commands per second of AHRS stamps "
        "(decimation) [Hz]",
        min=0.0,
        max=1000.0,
    ),
    ParamSpec(
        "start_enabled", True, "homing enabled at start (else wait for ~/enable true) [bool]", read_only=True
    ),
    ParamSpec(
        "require_geometry",
        True,
        "wait for usbl/geometry and refuse to start when it differs from this node's array [bool]",
        read_only=True,
    ),
    ParamSpec(
        "tdoa_tolerance",
        2e-5,
        "allowed excess of |TDOA| over a pair's baseline / sound speed before a TDOA array is rejected [s]",
        min=0.0,
        max=1e-3,
    ),
    frame_convention_spec(),
    ParamSpec(
        "body_frame_id",
        "",
        "frame_id of controller/wrench; empty: base_link_frd (ned_frd) or base_link (enu_flu)",
        read_only=True,
    ),
    ParamSpec(
        "diagnostics_period", 1.0, "period of /diagnostics reports [s]", min=0.1, max=60.0, read_only=True
    ),
    ParamSpec(
        "warn_period", 5.0, "shortest interval between warnings about rejected input [s]", min=0.1, max=3600.0
    ),
)


class HomingControllerNode(Node):
    """The controller node (see the module docstring)."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("controller", **kwargs)
        self.params = declare_parameters(self, PARAMETERS)
        p = self.params
        try:
            path = resolve_array_file(p["array"], package_share_path("config", "arrays"))
            self.array: UsblArray = load_array_file(path, p["sound_speed"])
        except ConfigError as exc:
            raise parameter_error(self, "array", exc) from exc
        try:
            self.vehicle: VehicleParams = load_vehicle(p["vehicle"])
        except ConfigError as exc:
            raise parameter_error(self, "vehicle", exc) from exc
        self.frames = conv.Frames.create(p["frame_convention"], body_frame_id=p["body_frame_id"])
        self._convention = self.frames.convention
        self._P = self.array.model.P  # H_Q⁻¹ H_Rᵀ for the TDOA check's direction fit
        self._law = self._make_law()
        self._warm_up()

        # Latest inputs (paper frames) and bookkeeping.
        self._tdoa: np.ndarray | None = None
        self._v: np.ndarray | None = None
        self._v_r: np.ndarray | None = None
        self._received: dict[str, float] = {}
        self._rejected: Counter[str] = Counter()
        self._last_rejection = ""
        self._ahrs_samples = 0
        self._commands = 0
        self._last_tau = np.zeros(3)
        self._last_V1 = float("nan")
        self._last_command_stamp: float | None = None
        self._enabled = bool(p["start_enabled"])
        self._geometry_ok = not p["require_geometry"]
        self._state = ""
        self.params.on_change(self._on_parameters)

        self._wrench_pub = self.create_publisher(WrenchStamped, "controller/wrench", RELIABLE_QOS)
        self._state_pub = self.create_publisher(String, "controller/state", STATE_QOS)
        self.create_subscription(Float64MultiArray, "usbl/tdoa", self._on_tdoa, SENSOR_QOS)
        self.create_subscription(TwistWithCovarianceStamped, "dvl/velocity", self._on_dvl_ground, SENSOR_QOS)
        self.create_subscription(
            TwistWithCovarianceStamped, "dvl/water_velocity", self._on_dvl_water, SENSOR_QOS
        )
        self.create_subscription(Imu, "ahrs/imu", self._on_imu, SENSOR_QOS)
        if p["require_geometry"]:
            self.create_subscription(String, "usbl/geometry", self._on_geometry, LATCHED_QOS)
        self.create_service(SetBool, "~/enable", self._on_enable)
        self._diagnostics = DiagnosticsReporter(self, self._report, p["diagnostics_period"])
        self._update_state()
        self.get_logger().info(
            f"array {p['array']!r} (fingerprint {self.array.fingerprint()}), vehicle {p['vehicle']!r}, "
            f"{self._law_name()}; homing {'enabled' if self._enabled else 'disabled'}"
            + ("; waiting for usbl/geometry" if p["require_geometry"] else "")
        )

    # ---------------------------------------------------------------------------------------------
    # Configuration

    def _gains(self) -> ControlGains:
        p = self.params
        return ControlGains(
            Vd=float(p["desired_speed"]),
            K1=np.array(p["K1"], dtype=float),
            k2=float(p["k2"]),
            K3=np.array(p["K3"], dtype=float),
            use_current=bool(p["use_current"]),
        )

    def _make_law(self) -> HomingController:
        return HomingController(
            self.array.model, self.vehicle, self._gains(), saturate=bool(self.params["saturate"])
        )

    def _law_name(self) -> str:
        return (
            "Section V law (known current)"
            if self.params["use_current"]
            else "Section IV law (current ignored)"
        )

    def _warm_up(self) -> None:
        """Evaluate the law once so that numba compiles (or loads its cache) before the first sample."""
        e1 = np.array([1.0, 0.0, 0.0])
        v = e1 * float(self.params["desired_speed"])
        self._law.compute(self.array.tdoa_from_direction(e1), v, v, np.zeros(3), np.eye(3))

    def _on_parameters(self, changed: Mapping[str, Any]) -> None:
        if changed.keys() & {"desired_speed", "K1", "k2", "K3", "use_current", "saturate"}:
            self._law = self._make_law()
            self.get_logger().info(f"law updated: {dict(changed)}")

    # ---------------------------------------------------------------------------------------------
    # Inputs

    def _reject(self, source: str, reason: str, detail: str) -> None:
        self._rejected[f"{source}_{reason}"] += 1
        self._last_rejection = f"{source}: {reason}: {detail}"
        self.get_logger().warning(
            f"rejected {source} ({reason}): {detail} [{sum(self._rejected.values())} rejected so far]",
            throttle_duration_sec=float(self.params["warn_period"]),
        )

    def _on_geometry(self, msg: String) -> None:
        try:
            info = conv.parse_geometry(msg)
        except conv.MessageError as exc:
            raise ConfigError(f"refusing to start: cannot read usbl/geometry from the driver: {exc}") from exc
        own = self.array
        theirs = info.array
        if info.fingerprint != own.fingerprint() or theirs.fingerprint() != info.fingerprint:
            raise ConfigError(
                "refusing to start: the driver's usbl/geometry differs from this controller's array "
                f"(driver: {info.source!r}, {theirs.n_receivers} receivers, Vp {theirs.sound_speed:g} m/s, "
                f"offset {theirs.offset.tolist()}, fingerprint {info.fingerprint}; controller: parameter "
                f"'array' = {self.params['array']!r}, {own.n_receivers} receivers, "
                f"Vp {own.sound_speed:g} m/s, "
                f"offset {own.offset.tolist()}, fingerprint {own.fingerprint()}). Give both nodes the same "
                "array file and sound_speed."
            )
        if not self._geometry_ok:
            self._geometry_ok = True
            self.get_logger().info(f"usbl/geometry matches (fingerprint {info.fingerprint}, {info.source!r})")
            self._update_state()

    def _on_tdoa(self, msg: Float64MultiArray) -> None:
        try:
            tdoa = conv.parse_tdoa(msg)
        except conv.MessageError as exc:
            self._reject("tdoa", RejectReason.BAD_MESSAGE.value, str(exc))
            return
        result = validate_tdoa(tdoa, self.array, float(self.params["tdoa_tolerance"]), self._P)
        if isinstance(result, Rejection):
            self._reject("tdoa", result.reason.value, result.detail)
            return
        self._tdoa = np.ascontiguousarray(result.tdoa)
        self._received["tdoa"] = time.monotonic()
        if self._state == "waiting":
            self._update_state()

    def _dvl(self, msg: TwistWithCovarianceStamped, source: str) -> np.ndarray | None:
        sample = conv.parse_twist(msg, self._convention)
        if not sample.linear_valid:
            self._reject(source, "invalid", "the sender marked the velocity invalid (covariance[0] = -1)")
            return None
        if not np.all(np.isfinite(sample.linear)):
            self._reject(source, "non_finite", "a velocity component is NaN or infinite")
            return None
        self._received[source] = time.monotonic()
        return sample.linear

    def _on_dvl_ground(self, msg: TwistWithCovarianceStamped) -> None:
        v = self._dvl(msg, "dvl_velocity")
        if v is not None:
            self._v = v
            if self._state == "waiting":
                self._update_state()

    def _on_dvl_water(self, msg: TwistWithCovarianceStamped) -> None:
        v_r = self._dvl(msg, "dvl_water_velocity")
        if v_r is not None:
            self._v_r = v_r
            if self._state == "waiting":
                self._update_state()

    def _on_imu(self, msg: Imu) -> None:
        """One AHRS sample: one evaluation of the law (unless decimated), one wrench."""
        s = conv.parse_imu(msg, self._convention)
        self._ahrs_samples += 1
        if not (np.all(np.isfinite(s.q)) and np.all(np.isfinite(s.omega))):
            self._reject("ahrs", "non_finite", "attitude or angular velocity is NaN or infinite")
            return
        self._received["ahrs"] = time.monotonic()
        rate = float(self.params["control_rate"])
        last = self._last_command_stamp
        if rate > 0.0 and last is not None and last <= s.stamp < last + 1.0 / rate - 1e-9:
            return
        self._last_command_stamp = s.stamp
        tau = np.zeros(3)
        if self._state == "homing":
            assert self._tdoa is not None and self._v is not None and self._v_r is not None
            out = self._law.compute(
                self._tdoa, self._v, self._v_r, s.omega, rot_from_quat(quat_normalize(s.q))
            )
            tau = out.tau
            self._last_V1 = float(out.V1)
        self._wrench_pub.publish(conv.build_wrench(tau[0], tau[1], tau[2], s.stamp, self.frames))
        self._last_tau = tau
        self._commands += 1

    def _on_enable(self, request: SetBool.Request, response: SetBool.Response) -> SetBool.Response:
        self._enabled = bool(request.data)
        self._update_state()
        if not self._enabled:
            # Zero the thrusters now, not at the next AHRS sample.
            stamp = self.get_clock().now().nanoseconds * 1e-9
            self._wrench_pub.publish(conv.build_wrench(0.0, 0.0, 0.0, stamp, self.frames))
            self._last_tau = np.zeros(3)
        response.success = True
        response.message = f"homing {'enabled' if self._enabled else 'disabled'}; state {self._state}"
        self.get_logger().info(response.message)
        return response

    # ---------------------------------------------------------------------------------------------
    # State and diagnostics

    def _missing(self) -> list[str]:
        missing = [] if self._geometry_ok else ["usbl/geometry"]
        for name, value in (
            ("usbl/tdoa", self._tdoa),
            ("dvl/velocity", self._v),
            ("dvl/water_velocity", self._v_r),
        ):
            if value is None:
                missing.append(name)
        return missing

    def _update_state(self) -> None:
        state = "disabled" if not self._enabled else ("waiting" if self._missing() else "homing")
        if state != self._state:
            self._state = state
            self._state_pub.publish(conv.build_state(state))
            if self._ahrs_samples:
                self.get_logger().info(f"state: {state}")

    def _report(self) -> Sequence[StatusReport]:
        now = time.monotonic()
        if self._state == "homing":
            level, message = conv.DiagnosticLevel.OK, f"homing ({self._law_name()})"
        elif self._state == "disabled":
            level, message = conv.DiagnosticLevel.OK, "homing disabled through ~/enable: zero wrench"
        else:
            level, message = conv.DiagnosticLevel.WARN, "waiting for " + ", ".join(self._missing())
        if self._rejected and level is conv.DiagnosticLevel.OK:
            message += f"; last rejected input: {self._last_rejection}"
        values: dict[str, object] = {
            "state": self._state,
            "enabled": self._enabled,
            "geometry": "verified" if self._geometry_ok else "waiting",
            "fingerprint": self.array.fingerprint(),
            "law": self._law_name(),
            "ahrs_samples": self._ahrs_samples,
            "commands": self._commands,
            "tau_u": float(self._last_tau[0]),
            "tau_q": float(self._last_tau[1]),
            "tau_r": float(self._last_tau[2]),
            "V1": self._last_V1,
            "control_rate": float(self.params["control_rate"]),
            "rejected_total": sum(self._rejected.values()),
        }
        for name in ("tdoa", "dvl_velocity", "dvl_water_velocity", "ahrs"):
            t = self._received.get(name)
            values[f"age_{name}_s"] = float("nan") if t is None else now - t
        values.update({f"rejected_{k}": n for k, n in sorted(self._rejected.items())})
        self._state_pub.publish(conv.build_state(self._state))
        return [StatusReport(level, "control", message, values)]


def main(args: Sequence[str] | None = None) -> int:
    """Entry point of the ``controller`` executable."""
    return run_node(HomingControllerNode, args)


if __name__ == "__main__":
    sys.exit(main())
