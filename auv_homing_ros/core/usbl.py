"""The USBL model of the paper's Section III (eqs. 3, 4), and the spherical-wave truth the simulator uses."""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any, NamedTuple

import numpy as np
from numba import njit

from auv_homing_ros.core.geometry import matvec3
from auv_homing_ros.core.vec import Vec3, div, neg, norm, vec3

__all__ = [
    "UsblArray",
    "UsblGeometryError",
    "UsblModel",
    "arrival_fit",
    "arrival_times",
    "arrival_times_into",
    "direction_from_tdoa",
    "direction_of",
    "direction_of_arrivals",
    "pair_indices",
    "plane_wave_into",
    "plane_wave_tdoa",
    "semi_spherical_array",
    "tdoa_from_arrivals",
    "tdoa_from_arrivals_into",
    "tdoa_from_direction",
    "tdoa_from_direction_into",
    "tetrahedral_array",
]

#: Smallest acceptable ratio of the smallest to the largest singular value of H_R. Below it the
#: receivers are (numerically) coplanar or collinear and d = −H_Q⁻¹ H_Rᵀ Δ is not defined.
MIN_SINGULAR_RATIO = 1e-3


class UsblGeometryError(ValueError):
    """The receiver geometry cannot give a direction (too few, coplanar, or malformed)."""


class UsblModel(NamedTuple):
    """The precomputed matrices the control law needs (passed to compiled code).

    ``H_R`` (M×3) [m]; ``P = H_Q⁻¹ H_Rᵀ`` (3×M) [1/s], so that d = −P Δ; ``Vp`` [m/s].
    """

    H_R: np.ndarray
    P: np.ndarray
    Vp: float


def pair_indices(n: int) -> np.ndarray:
    """Receiver index pairs (i, j), 0-based, in the paper's order (1,2),(1,3),…,(N−1,N); shape (M, 2)."""
    return np.array([(i, j) for i in range(n) for j in range(i + 1, n)], dtype=np.int64).reshape(-1, 2)


@dataclass(frozen=True)
class UsblArray:
    """A hydrophone array: geometry, sound speed and the paper's matrices H_R, H_Q.

    Build with :meth:`create`, which refuses geometries that cannot give a direction.
    """

    receivers: np.ndarray
    """(N, 3) receiver positions, body frame (FRD), relative to the array centre [m]."""
    offset: np.ndarray
    """(3,) array centre relative to the centre of mass, body frame [m]."""
    sound_speed: float
    """Vp, speed of sound in water [m/s]."""
    pairs: np.ndarray = field(repr=False)
    """(M, 2) receiver index pairs in the paper's order."""
    H_R: np.ndarray = field(repr=False)
    """(M, 3) baselines r_i − r_j per pair [m]."""
    H_Q: np.ndarray = field(repr=False)
    """(3, 3) H_Rᵀ H_R / Vp [m·s]."""

    @classmethod
    def create(
        cls, receivers: object, offset: object = (0.0, 0.0, 0.0), sound_speed: float = 1500.0
    ) -> UsblArray:
        """Validate the geometry and precompute H_R and H_Q.

        Raises :class:`UsblGeometryError` naming the problem: wrong shape, non-finite values, fewer than
        4 receivers, coplanar/collinear receivers (H_Q singular or ill-conditioned), bad sound speed.
        """
        rec = np.asarray(receivers, dtype=float)
        off = np.asarray(offset, dtype=float)
        if rec.ndim != 2 or rec.shape[1] != 3:
            raise UsblGeometryError(
                f"receivers must be an N×3 list of [x, y, z] in metres, got shape {rec.shape}"
            )
        if off.shape != (3,):
            raise UsblGeometryError(f"offset must be 3 numbers [x, y, z] in metres, got shape {off.shape}")
        if not (np.all(np.isfinite(rec)) and np.all(np.isfinite(off))):
            raise UsblGeometryError("receivers and offset must be finite numbers")
        if not (np.isfinite(sound_speed) and sound_speed > 0.0):
            raise UsblGeometryError(f"sound_speed must be a positive number of m/s, got {sound_speed}")
        n = rec.shape[0]
        if n < 4:
            raise UsblGeometryError(
                f"at least 4 non-coplanar receivers are needed for a 3-D direction, got {n}"
            )
        pairs = pair_indices(n)
        H_R = rec[pairs[:, 0]] - rec[pairs[:, 1]]
        sv = np.linalg.svd(H_R, compute_uv=False)
        if sv[0] <= 0.0 or sv[-1] / sv[0] < MIN_SINGULAR_RATIO:
            raise UsblGeometryError(
                "receivers are coplanar or collinear: H_Q is singular or ill-conditioned "
                f"(singular values of H_R {np.array2string(sv, precision=3)}; ratio {sv[-1] / sv[0]:.2e} "
                f"< {MIN_SINGULAR_RATIO:g}); place at least 4 receivers off one plane"
            )
        H_Q = H_R.T @ H_R / sound_speed
        for a in (rec, off, pairs, H_R, H_Q):
            a.setflags(write=False)
        return cls(rec, off, float(sound_speed), pairs, H_R, H_Q)

    @property
    def n_receivers(self) -> int:
        """N, the number of hydrophones."""
        return int(self.receivers.shape[0])

    @property
    def n_pairs(self) -> int:
        """M = N(N−1)/2, the number of TDOAs."""
        return int(self.pairs.shape[0])

    @property
    def model(self) -> UsblModel:
        """The matrices the compiled control law uses: H_R, P = H_Q⁻¹ H_Rᵀ and Vp."""
        P = np.linalg.solve(self.H_Q, self.H_R.T)
        return UsblModel(np.ascontiguousarray(self.H_R), np.ascontiguousarray(P), self.sound_speed)

    @cached_property
    def baselines(self) -> np.ndarray:
        """(M,) baseline lengths |r_i − r_j| per pair [m] (read-only; computed once per array)."""
        b = np.linalg.norm(self.H_R, axis=1)
        b.setflags(write=False)
        return b

    @property
    def max_tdoa(self) -> float:
        """Largest physically possible |Δ|: the longest baseline over Vp [s]."""
        return float(np.max(self.baselines) / self.sound_speed)

    @cached_property
    def subset_cache(self) -> dict[bytes, object]:
        """Memo of per-pair-subset fit matrices, filled and read by the ping check.

        (The array is immutable, so anything derived from its geometry can be kept with it.)
        """
        return {}

    def fingerprint(self) -> str:
        """A short hash of receivers, offset, sound speed and pair order (to match driver and controller).

        Values are rounded to 1 µm and 1 mm/s so that a YAML round trip does not change it.
        """
        h = hashlib.sha256()
        h.update(np.round(self.receivers, 6).tobytes())
        h.update(np.round(self.offset, 6).tobytes())
        h.update(np.round(np.array([self.sound_speed]), 3).tobytes())
        h.update(self.pairs.tobytes())
        return h.hexdigest()[:16]

    def tdoa_from_direction(self, d: np.ndarray) -> np.ndarray:
        """Eq. (4): Δ = −H_R d / Vp for a body-frame direction ``d`` (3,) [s]."""
        return tdoa_from_direction(self.H_R, self.sound_speed, np.asarray(d, dtype=float))

    def direction_from_tdoa(self, tdoa: np.ndarray) -> np.ndarray:
        """D = −H_Q⁻¹ H_Rᵀ Δ (paper, after eq. 4): least-squares direction, body frame (not normalised)."""
        return direction_from_tdoa(self.model.P, np.asarray(tdoa, dtype=float))


@njit(cache=True, error_model="numpy")
def tdoa_from_direction_into(out: np.ndarray, H_R: np.ndarray, Vp: float, d: Any) -> None:
    """Eq. (4) into ``out`` (M,): Δ = −H_R d / Vp [s].

    ``H_R`` (M×3) [m], ``Vp`` [m/s], ``d`` (3,) body frame (an array or a :data:`~.vec.Vec3`).
    """
    inv_Vp = 1.0 / Vp  # one division, not M
    for i in range(H_R.shape[0]):
        out[i] = -(H_R[i, 0] * d[0] + H_R[i, 1] * d[1] + H_R[i, 2] * d[2]) * inv_Vp


@njit(cache=True, error_model="numpy")
def tdoa_from_direction(H_R: np.ndarray, Vp: float, d: np.ndarray) -> np.ndarray:
    """:func:`tdoa_from_direction_into` a new array: Δ (M,) [s]."""
    out = np.empty(H_R.shape[0])
    tdoa_from_direction_into(out, H_R, Vp, d)
    return out


@njit(cache=True, error_model="numpy")
def direction_of(P: np.ndarray, tdoa: np.ndarray) -> Vec3:
    """D = −H_Q⁻¹ H_Rᵀ Δ = −P Δ with ``P = H_Q⁻¹ H_Rᵀ`` (3×M); Δ (M,) [s] → d, body frame."""
    return neg(matvec3(P, tdoa))


@njit(cache=True, error_model="numpy")
def arrival_fit(P: np.ndarray, pairs: np.ndarray, n: int) -> np.ndarray:
    """W = P T (3×N) [1/s]: the fit −P Δ of :func:`direction_of` applied to the arrival times.

    Δ = T t is linear in the arrivals t (N,) (row k of T is +1 at receiver i and −1 at j for the
    pair (i, j) = ``pairs[k]``), so −P Δ = −W t, with 3×N products instead of M differences and a
    3×M product. ``P`` (3×M) [1/s], ``pairs`` (M×2), ``n`` receivers.
    """
    W = np.zeros((3, n))
    for k in range(pairs.shape[0]):
        i, j = pairs[k, 0], pairs[k, 1]
        for a in range(3):
            W[a, i] += P[a, k]
            W[a, j] -= P[a, k]
    return W


@njit(cache=True, error_model="numpy")
def direction_of_arrivals(W: np.ndarray, t: np.ndarray) -> Vec3:
    """d̂ = −P Δ of the arrival times ``t`` (N,) [s] themselves, ``W`` = :func:`arrival_fit` (3×N).

    The rows of W sum to zero (T maps equal arrivals to Δ = 0), so −W t = −W (t − t₀): the times
    are taken relative to the first arrival: t_i − t₀ is exact in floating point wherever the pair
    differences are (times within a factor two), and keeps the sum at the magnitude of Δ, not of
    the times of flight.
    """
    t0 = t[0]
    acc0 = 0.0
    acc1 = 0.0
    acc2 = 0.0
    for i in range(1, t.shape[0]):
        dt = t[i] - t0
        acc0 += W[0, i] * dt
        acc1 += W[1, i] * dt
        acc2 += W[2, i] * dt
    return -acc0, -acc1, -acc2


@njit(cache=True, error_model="numpy")
def direction_from_tdoa(P: np.ndarray, tdoa: np.ndarray) -> np.ndarray:
    """:func:`direction_of` as an array (3,)."""
    return np.array(direction_of(P, tdoa))


@njit(cache=True, error_model="numpy")
def plane_wave_into(out: np.ndarray, H_R: np.ndarray, Vp: float, d_hat: Vec3) -> Vec3:
    """The law's input from one fitted ping: ``Δ_eq = −H_R d / Vp`` into ``out`` (M,) [s].

    Returns the unit direction d = d̂/‖d̂‖. ``d̂`` is a least-squares direction (``−P Δ``, or a
    robust fit's), ``‖d̂‖ > 0``; ``H_R`` (M×3) [m], ``Vp`` [m/s]. ``Δ_eq`` is the exact plane wave
    of the unit direction, so that the law's ``−P Δ_eq`` is ``d`` itself (``P H_R = Vp I``): every
    path feeds the law this (the convention is stated in :mod:`auv_homing_ros.core.control`).
    """
    d = div(d_hat, norm(d_hat))
    tdoa_from_direction_into(out, H_R, Vp, d)
    return d


@njit(cache=True, error_model="numpy")
def plane_wave_tdoa(H_R: np.ndarray, Vp: float, d_hat: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`plane_wave_into` of arrays: ``(d (3,), Δ_eq (M,))``."""
    out = np.empty(H_R.shape[0])
    d = plane_wave_into(out, H_R, Vp, vec3(d_hat))
    return np.array(d), out


@njit(cache=True, error_model="numpy")
def arrival_times_into(
    out: np.ndarray, receivers: np.ndarray, offset: Any, p: Any, R: Any, pinger: Any, c: float
) -> None:
    """Spherical-wave time of flight from the pinger to each hydrophone [s] into ``out`` (N,).

    ``receivers`` (N×3) and ``offset`` (3,) body frame [m]; ``p`` (3,) vehicle centre of mass and
    ``pinger`` (3,) in {I} [m]; ``R`` {B}→{I} (rows: a 3×3 array or a :data:`~.vec.Mat3`); ``c``
    sound speed [m/s]. Vehicle motion during the sub-millisecond crossing of the array is neglected
    (‖v‖ ≪ Vp, as in the paper).
    """
    for i in range(receivers.shape[0]):
        y = (offset[0] + receivers[i, 0], offset[1] + receivers[i, 1], offset[2] + receivers[i, 2])
        dist2 = 0.0
        for a in range(3):  # component a of pinger − (p + R (offset + r_i))
            x_a = p[a] + R[a][0] * y[0] + R[a][1] * y[1] + R[a][2] * y[2]
            dist2 += (pinger[a] - x_a) ** 2
        out[i] = np.sqrt(dist2) / c


@njit(cache=True, error_model="numpy")
def arrival_times(
    receivers: np.ndarray, offset: np.ndarray, p: np.ndarray, R: np.ndarray, pinger: np.ndarray, c: float
) -> np.ndarray:
    """:func:`arrival_times_into` a new array (N,) [s] (simulation truth)."""
    t = np.empty(receivers.shape[0])
    arrival_times_into(t, receivers, offset, p, R, pinger, c)
    return t


@njit(cache=True, error_model="numpy")
def tdoa_from_arrivals_into(out: np.ndarray, arrivals: np.ndarray, pairs: np.ndarray) -> None:
    """Δ_k = t_i − t_j for each pair (i, j) in ``pairs`` (M×2, paper order) [s], into ``out`` (M,)."""
    for k in range(pairs.shape[0]):
        out[k] = arrivals[pairs[k, 0]] - arrivals[pairs[k, 1]]


@njit(cache=True, error_model="numpy")
def tdoa_from_arrivals(arrivals: np.ndarray, pairs: np.ndarray) -> np.ndarray:
    """:func:`tdoa_from_arrivals_into` a new array (M,) [s]."""
    out = np.empty(pairs.shape[0])
    tdoa_from_arrivals_into(out, arrivals, pairs)
    return out


def semi_spherical_array(radius: float = 0.25) -> np.ndarray:
    """The paper's 17-receiver semi-spherical array facing forward (+x_B), radius in metres.

    The paper names the array but prints no coordinates; this is a symmetric layout of that kind:
    one receiver on the forward pole, a ring of 8 at 45° from the pole and a ring of 8 on the
    equator (x = 0), rotated by 22.5° against the first ring. Returns (17, 3), body frame.
    """
    pts = [np.array([radius, 0.0, 0.0])]
    for polar_deg, phase_deg in ((45.0, 0.0), (90.0, 22.5)):
        polar = np.radians(polar_deg)
        for k in range(8):
            az = np.radians(phase_deg + 45.0 * k)
            pts.append(
                radius * np.array([np.cos(polar), np.sin(polar) * np.cos(az), np.sin(polar) * np.sin(az)])
            )
    return np.round(np.array(pts), 6)


def tetrahedral_array(size: float = 0.15) -> np.ndarray:
    """A minimal 4-receiver non-coplanar array: a forward tip and a triangle in the y–z plane; (4, 3) [m]."""
    s = size
    return np.round(
        np.array(
            [
                [s, 0.0, 0.0],
                [0.0, s, 0.0],
                [0.0, -0.5 * s, 0.866025 * s],
                [0.0, -0.5 * s, -0.866025 * s],
            ]
        ),
        6,
    )
