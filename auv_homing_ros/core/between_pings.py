"""Between pings: the last measured direction carried along with the attitude change (ḋ = −S(ω) d, eq. 4)."""

from __future__ import annotations

from typing import Any

import numpy as np
from numba import njit

from auv_homing_ros.core.usbl import tdoa_from_direction_into
from auv_homing_ros.core.vec import Mat3, Vec3, mat3, mat_t_vec, mat_vec, vec3

__all__ = ["rotate_direction", "rotated_direction", "rotated_tdoa", "rotated_tdoa_into"]


@njit(cache=True, error_model="numpy")
def rotated_direction(d_ping: Any, R_ping: np.ndarray, R_now: Mat3) -> Vec3:
    """d_now = R_nowᵀ R_ping d_ping: a body-frame direction (3,) carried from ``R_ping`` to ``R_now``.

    ``R_ping`` (3×3 array), ``R_now`` (:data:`~.vec.Mat3`) {B}→{I} at the ping and now. Exact for a
    pure rotation.
    """
    w = mat_vec(mat3(R_ping), vec3(d_ping))  # direction in {I}
    return mat_t_vec(R_now, w)


@njit(cache=True, error_model="numpy")
def rotate_direction(d_ping: np.ndarray, R_ping: np.ndarray, R_now: np.ndarray) -> np.ndarray:
    """:func:`rotated_direction` of arrays (3,), ``R_now`` a 3×3 array."""
    return np.array(rotated_direction(d_ping, R_ping, mat3(R_now)))


@njit(cache=True, error_model="numpy")
def rotated_tdoa_into(
    out: np.ndarray, d_ping: Any, R_ping: np.ndarray, R_now: Mat3, H_R: np.ndarray, Vp: float
) -> None:
    """Δ_eq = −H_R (R_nowᵀ R_ping d_ping) / Vp into ``out`` (M,) [s] (:func:`rotated_direction`)."""
    tdoa_from_direction_into(out, H_R, Vp, rotated_direction(d_ping, R_ping, R_now))


@njit(cache=True, error_model="numpy")
def rotated_tdoa(
    d_ping: np.ndarray, R_ping: np.ndarray, R_now: np.ndarray, H_R: np.ndarray, Vp: float
) -> np.ndarray:
    """:func:`rotated_tdoa_into` a new array (M,) [s], ``R_now`` a 3×3 array."""
    out = np.empty(H_R.shape[0])
    rotated_tdoa_into(out, d_ping, R_ping, mat3(R_now), H_R, Vp)
    return out
