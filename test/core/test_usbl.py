"""USBL model (paper Section III): pair order, eq. (4) and its least-squares inverse, geometry checks."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from auv_homing_ros.core.usbl import (
    UsblArray,
    UsblGeometryError,
    arrival_fit,
    arrival_times,
    direction_of_arrivals,
    pair_indices,
    semi_spherical_array,
    tdoa_from_arrivals,
    tetrahedral_array,
)

coords = st.floats(-0.5, 0.5, allow_nan=False)


def unit_vectors() -> st.SearchStrategy[np.ndarray]:
    return (
        st.tuples(coords, coords, coords)
        .map(np.array)
        .filter(lambda v: np.linalg.norm(v) > 1e-3)
        .map(lambda v: v / np.linalg.norm(v))
    )


def arrays() -> st.SearchStrategy[np.ndarray]:
    """Random receiver sets (4 to 12 receivers) that are far from coplanar."""

    def well_spread(r: np.ndarray) -> bool:
        H = r[:, None, :] - r[None, :, :]
        sv = np.linalg.svd(H.reshape(-1, 3), compute_uv=False)
        return bool(sv[0] > 1e-6 and sv[-1] > 0.05 * sv[0])

    return (
        st.integers(4, 12)
        .flatmap(lambda n: st.lists(st.tuples(coords, coords, coords), min_size=n, max_size=n))
        .map(np.array)
        .filter(well_spread)
    )


def test_pair_order_is_the_papers() -> None:
    assert pair_indices(4).tolist() == [[0, 1], [0, 2], [0, 3], [1, 2], [1, 3], [2, 3]]
    assert pair_indices(17).shape == (136, 2)


@settings(max_examples=300, deadline=None)
@given(receivers=arrays(), d=unit_vectors())
def test_direction_round_trip(receivers: np.ndarray, d: np.ndarray) -> None:
    """d → Δ (eq. 4) → d = −H_Q⁻¹ H_Rᵀ Δ recovers d for any non-coplanar array."""
    a = UsblArray.create(receivers, (0.0, 0.0, 0.0), 1500.0)
    tdoa = a.tdoa_from_direction(d)
    assert tdoa.shape == (a.n_pairs,)
    np.testing.assert_allclose(a.direction_from_tdoa(tdoa), d, atol=1e-9)
    # The paper's Δ1 = t1 − t2 sign convention: the receiver nearer the source hears it first.
    i, j = a.pairs[0]
    assert np.sign(tdoa[0]) == pytest.approx(-np.sign(np.dot(d, receivers[i] - receivers[j])))


@settings(max_examples=200, deadline=None)
@given(receivers=arrays(), d=unit_vectors(), t0=st.floats(0.0, 2.0), noise=st.floats(0.0, 1e-5))
def test_arrival_fit_is_the_fit_of_the_pair_differences(
    receivers: np.ndarray, d: np.ndarray, t0: float, noise: float
) -> None:
    """−W t (W = P T) equals −P Δ of the same arrivals, to rounding, for any times of flight."""
    a = UsblArray.create(receivers, (0.0, 0.0, 0.0), 1500.0)
    rng = np.random.default_rng(len(receivers))
    t = t0 - receivers @ d / 1500.0 + noise * rng.standard_normal(len(receivers))
    W = arrival_fit(a.model.P, a.pairs, len(receivers))
    assert W.shape == (3, len(receivers))
    np.testing.assert_allclose(W.sum(axis=1), 0.0, atol=1e-9 * np.abs(W).max())
    expected = a.direction_from_tdoa(tdoa_from_arrivals(t, a.pairs))
    np.testing.assert_allclose(direction_of_arrivals(W, t), expected, rtol=1e-9, atol=1e-12)


@settings(max_examples=100, deadline=None)
@given(
    receivers=st.lists(st.tuples(coords, coords), min_size=4, max_size=10).map(np.array),
    normal=unit_vectors(),
)
def test_coplanar_arrays_are_refused(receivers: np.ndarray, normal: np.ndarray) -> None:
    """Receivers on one plane (any orientation) give a singular H_Q: refused with the reason."""
    basis = np.linalg.svd(normal.reshape(1, 3))[2][1:]  # two unit vectors orthogonal to the normal
    planar = receivers @ basis + 0.3 * normal
    with pytest.raises(UsblGeometryError, match="coplanar"):
        UsblArray.create(planar, (0.0, 0.0, 0.0), 1500.0)


def test_too_few_and_malformed_are_refused() -> None:
    with pytest.raises(UsblGeometryError, match="at least 4"):
        UsblArray.create([[0, 0, 0], [1, 0, 0], [0, 1, 0]], (0, 0, 0), 1500.0)
    with pytest.raises(UsblGeometryError, match="N×3"):
        UsblArray.create([[0, 0], [1, 0], [0, 1], [1, 1]], (0, 0, 0), 1500.0)
    with pytest.raises(UsblGeometryError, match="sound_speed"):
        UsblArray.create(tetrahedral_array(), (0, 0, 0), -1.0)


def test_presets_are_well_conditioned() -> None:
    for rec in (semi_spherical_array(), tetrahedral_array()):
        a = UsblArray.create(rec, (2.0, 0.0, 0.0), 1500.0)
        assert np.linalg.cond(a.H_Q) < 20
    assert semi_spherical_array().shape == (17, 3)


def test_spherical_arrivals_approach_the_plane_wave_far_away() -> None:
    """The simulator's spherical truth agrees with eq. (4) when the source is far (plane-wave limit)."""
    a = UsblArray.create(semi_spherical_array(), (2.0, 0.0, 0.0), 1500.0)
    d = np.array([0.6, 0.48, 0.64])
    for dist, tol in ((1e3, 1e-3), (1e5, 1e-5)):
        pinger = a.offset + dist * d  # vehicle at the origin, level, heading north
        t = arrival_times(a.receivers, a.offset, np.zeros(3), np.eye(3), pinger, 1500.0)
        d_hat = a.direction_from_tdoa(tdoa_from_arrivals(t, a.pairs))
        assert np.linalg.norm(d_hat - d) < tol


def test_fingerprint_changes_with_geometry() -> None:
    a = UsblArray.create(tetrahedral_array(), (2.0, 0.0, 0.0), 1500.0)
    b = UsblArray.create(tetrahedral_array(), (2.0, 0.0, 0.0), 1500.0)
    c = UsblArray.create(tetrahedral_array()[[1, 0, 2, 3]], (2.0, 0.0, 0.0), 1500.0)
    assert a.fingerprint() == b.fingerprint() != c.fingerprint()
