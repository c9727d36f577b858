"""The symmetric banded LDL^T-type solver of the implicit integrator against numpy's dense solve."""
from __future__ import annotations

import numpy as np
import pytest

from viscogym.physics.banded import HALF_BAND, add_block, add_diagonal, add_sym, band_factor, band_lu_solve, band_storage


def dense_of(band, m):
    """The m x m matrix held in (row, col - row + HALF_BAND) band storage."""
    a = np.zeros((m, m))
    for r in range(m):
        for off in range(-HALF_BAND, HALF_BAND + 1):
            if 0 <= r + off < m:
                a[r, r + off] = band[r, off + HALF_BAND]
    return a


def _random_symmetric_band(rng, m, diag):
    dense = np.zeros((m, m))
    for r in range(m):
        for c in range(r, min(m, r + HALF_BAND + 1)):
            dense[r, c] = dense[c, r] = rng.standard_normal()
    return dense + np.diag(diag)


@pytest.mark.parametrize("n", [3, 12, 40])
def test_band_solver_matches_dense_solve(n):
    """On an indefinite matrix, as the Jacobian can be (compressed bonds): pivots of both signs."""
    rng = np.random.default_rng(7 + n)
    m = 2 * n
    dense = _random_symmetric_band(rng, m, np.where(np.arange(m) % 3 == 0, -20.0, 20.0))
    band, rhs = band_storage(n)
    assert band.shape == (m + HALF_BAND, 2 * HALF_BAND + 1) and rhs.shape == (m + HALF_BAND,)
    for r in range(m):
        for c in range(max(0, r - HALF_BAND), min(m, r + HALF_BAND + 1)):
            band[r, c - r + HALF_BAND] = dense[r, c]
    for r in range(m, m + HALF_BAND):                  # the identity padding rows
        band[r, HALF_BAND] = 1.0
    assert np.array_equal(dense_of(band, m), dense)
    x = rng.standard_normal(m)
    rhs[:m] = dense @ x
    assert band_factor(band, m)
    band_lu_solve(band, rhs, m)
    # condition number of these matrices ~ 10: round-off 1e-14
    assert np.allclose(rhs[:m], x, rtol=0, atol=1e-12)
    assert np.allclose(rhs[:m], np.linalg.solve(dense, dense @ x), rtol=0, atol=1e-12)


def test_zero_pivot_is_refused():
    band, _ = band_storage(3)
    for r in range(6, band.shape[0]):
        band[r, HALF_BAND] = 1.0
    band[0, HALF_BAND] = 0.0
    assert not band_factor(band, 6)
    band[0, HALF_BAND] = np.nan
    assert not band_factor(band, 6)


def test_blocks_land_where_the_layout_says():
    """add_block(a, b) fills rows 2a, 2a+1 x columns 2b, 2b+1 of the interleaved (x0, y0, x1, ...)
    layout; add_sym adds the transpose at (b, a), add_diagonal a symmetric block at (a, a), each
    only the upper band unless told the lower too."""
    n = 4
    band, _ = band_storage(n)
    add_block(band, 1, 1, 1.0, 2.0, 3.0, 4.0)
    add_sym(band, 0, 2, 5.0, 6.0, 7.0, 8.0, True)
    add_diagonal(band, 3, 9.0, 10.0, 11.0, True)
    a = dense_of(band, 2 * n)
    want = np.zeros((8, 8))
    want[2:4, 2:4] = [[1.0, 2.0], [3.0, 4.0]]
    want[0:2, 4:6] = [[5.0, 6.0], [7.0, 8.0]]
    want[4:6, 0:2] = [[5.0, 7.0], [6.0, 8.0]]
    want[6:8, 6:8] = [[9.0, 10.0], [10.0, 11.0]]
    assert np.array_equal(a, want)
    upper, _ = band_storage(n)
    add_sym(upper, 0, 2, 5.0, 6.0, 7.0, 8.0, False)
    add_diagonal(upper, 3, 9.0, 10.0, 11.0, False)
    want_upper = np.zeros((8, 8))
    want_upper[0:2, 4:6] = [[5.0, 6.0], [7.0, 8.0]]
    want_upper[6:8, 6:8] = [[9.0, 10.0], [0.0, 11.0]]
    np.testing.assert_array_equal(dense_of(upper, 2 * n), want_upper)
