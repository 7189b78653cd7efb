"""Sensor mounting: where a sensor sits on the vehicle and how its samples come to the body frame.

A sensor's frame {S} is rotated by ``R`` (its axes in the body frame {B}: a vector ``x_s`` in {S}
is ``R x_s`` in {B}, the rotation of the tf transform body → sensor) and placed at ``r`` (body
frame, from the centre of mass) [m]. Everything here is in the paper's body frame FRD (a mounting
declared in FLU is mapped by :func:`auv_homing_ros.interfaces.conversions.mount_from_ros`).

- DVL: it measures the velocity of its own point in its own axes, ``v_s = Rᵀ (v + ω × r)``; the
  centre of mass's is ``v = R v_s − ω × r``, over ground and through the water alike (the current
  is uniform).
- AHRS: it reports its own attitude ``R_S = R_B R`` ({S}→{I}) and rates ``ω_s = Rᵀ ω``, so
  ``q_B = q_S ⊗ q̄_R`` and ``ω = R ω_s``.
- USBL: a direction ``d_s`` in its axes is ``R d_s`` in the body; with a range ρ from the
  transceiver, the direction from the centre of mass is ``(r + ρ R d_s)/‖r + ρ R d_s‖``.

The ``*_in_sensor`` methods are the inverse maps: what a sensor mounted so measures (the simulator).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import NamedTuple

import numpy as np

from auv_homing_ros.core.geometry import cross, quat_from_rot, quat_multiply, rot_from_rpy

__all__ = ["Mount", "SensorMounts"]


def _conjugate(q: np.ndarray) -> np.ndarray:
    return np.array([q[0], -q[1], -q[2], -q[3]])


@dataclass(frozen=True)
class Mount:
    """One sensor's expected ``frame_id``, rotation ``R`` ({S} axes → {B}) and lever arm ``r`` [m]."""

    frame_id: str | None = None
    """The frame id its messages must carry; None: not checked (no frame id on the path)."""
    R: np.ndarray = field(default_factory=lambda: np.eye(3))
    r: np.ndarray = field(default_factory=lambda: np.zeros(3))

    @classmethod
    def create(
        cls,
        frame_id: str | None = None,
        rpy_deg: Sequence[float] = (0.0, 0.0, 0.0),
        lever_arm: Sequence[float] = (0.0, 0.0, 0.0),
    ) -> Mount:
        """A mounting from roll, pitch, yaw [deg] (ZYX, of {S} in {B}) and the lever arm [m], body FRD."""
        roll, pitch, yaw = np.radians(np.asarray(rpy_deg, dtype=float))
        R = rot_from_rpy(float(roll), float(pitch), float(yaw))
        return cls(frame_id, R, np.asarray(lever_arm, dtype=float).copy())

    @cached_property
    def q(self) -> np.ndarray:
        """The mounting rotation as a unit quaternion ``[w, x, y, z]``."""
        return quat_from_rot(np.ascontiguousarray(self.R))

    @cached_property
    def is_identity(self) -> bool:
        """No rotation and no lever arm (the body frame at the centre of mass)."""
        return bool(np.array_equal(self.R, np.eye(3)) and not np.any(self.r))

    def frame_problem(self, frame_id: str | None) -> str | None:
        """None when ``frame_id`` is the expected one (or either is unknown), else why not."""
        if self.frame_id is None or frame_id is None or frame_id == self.frame_id:
            return None
        return f"frame_id {frame_id!r} is not the expected {self.frame_id!r}"

    # Sensor → body (the controller)

    def vector_to_body(self, x_s: np.ndarray) -> np.ndarray:
        """``R x_s``: a free vector (a direction, a rate) from sensor to body axes."""
        out: np.ndarray = self.R @ np.asarray(x_s, dtype=float)
        return out

    def velocity_to_body(self, v_s: np.ndarray, omega: np.ndarray) -> np.ndarray:
        """``v = R v_s − ω × r``: the velocity of the centre of mass from the sensor's [m/s]."""
        return self.vector_to_body(v_s) - cross(np.asarray(omega, dtype=float), self.r)

    def attitude_to_body(self, q_s: np.ndarray) -> np.ndarray:
        """``q_B = q_S ⊗ q̄_R``: the body's attitude from the sensor's (unit quaternions)."""
        return quat_multiply(np.asarray(q_s, dtype=float), _conjugate(self.q))

    def covariance_to_body(self, cov: np.ndarray) -> np.ndarray:
        """``R C Rᵀ`` of a 3×3 covariance in sensor axes."""
        out: np.ndarray = self.R @ np.asarray(cov, dtype=float).reshape(3, 3) @ self.R.T
        return out

    def direction_from_centre(self, d_body: np.ndarray, range_m: float) -> np.ndarray:
        """``(r + ρ d)/‖r + ρ d‖``: a body unit direction ``d`` from the transceiver, from the centre."""
        w = self.r + float(range_m) * np.asarray(d_body, dtype=float)
        n = float(np.linalg.norm(w))
        return w / n if n > 0.0 else np.asarray(d_body, dtype=float).copy()

    # Body → sensor (the simulator)

    def vector_in_sensor(self, x: np.ndarray) -> np.ndarray:
        """``Rᵀ x``: a free vector from body to sensor axes."""
        out: np.ndarray = self.R.T @ np.asarray(x, dtype=float)
        return out

    def velocity_in_sensor(self, v: np.ndarray, omega: np.ndarray) -> np.ndarray:
        """``Rᵀ (v + ω × r)``: what the sensor measures of the centre of mass's velocity ``v`` [m/s]."""
        return self.vector_in_sensor(
            np.asarray(v, dtype=float) + cross(np.asarray(omega, dtype=float), self.r)
        )

    def attitude_in_sensor(self, q: np.ndarray) -> np.ndarray:
        """``q_S = q_B ⊗ q_R``: the sensor's attitude from the body's."""
        return quat_multiply(np.asarray(q, dtype=float), self.q)


class SensorMounts(NamedTuple):
    """The mountings of the controller's sensors (identity and no frame check by default)."""

    dvl: Mount = Mount()
    ahrs: Mount = Mount()
    usbl: Mount = Mount()
