"""Symmetric banded linear algebra for the implicit integrator's Newton matrix (numba).

A matrix of half bandwidth HALF_BAND is stored by rows, ``band[r, c - r + HALF_BAND]`` = A[r, c],
with HALF_BAND identity rows of padding below the matrix so that every elimination loop has the
fixed trip count HALF_BAND (the compiler unrolls it). In the interleaved layout (x0, y0, x1, y1,
...) of a chain whose beads couple to two neighbours on each side, HALF_BAND = 5.
"""
import math

import numpy as np

from viscogym.physics.jit import kernel

HALF_BAND = 5


@kernel(inline="always")
def add_block(band, a, bb, m11, m12, m21, m22):
    """band[2a:2a+2, 2bb:2bb+2] += [[m11, m12], [m21, m22]] in (row, col - row + HALF_BAND) storage."""
    ra = 2 * a
    cb = 2 * bb
    band[ra, cb - ra + HALF_BAND] += m11
    band[ra, cb + 1 - ra + HALF_BAND] += m12
    band[ra + 1, cb - ra - 1 + HALF_BAND] += m21
    band[ra + 1, cb - ra + HALF_BAND] += m22


@kernel(inline="always")
def add_sym(band, a, bb, m11, m12, m21, m22, lower):
    """Add block (a, bb), a < bb (in the upper band), and, if ``lower``, its transpose at (bb, a)."""
    add_block(band, a, bb, m11, m12, m21, m22)
    if lower:
        add_block(band, bb, a, m11, m21, m12, m22)


@kernel(inline="always")
def add_diagonal(band, a, m11, m12, m22, lower):
    """Add the symmetric block [[m11, m12], [m12, m22]] at (a, a): its upper triangle, and, if
    ``lower``, the entry below the diagonal."""
    ra = 2 * a
    band[ra, HALF_BAND] += m11
    band[ra, HALF_BAND + 1] += m12
    if lower:
        band[ra + 1, HALF_BAND - 1] += m12
    band[ra + 1, HALF_BAND] += m22


@kernel
def band_storage(n):
    """Band matrix and right-hand side for n beads, padded with HALF_BAND identity rows so that
    every elimination loop has the fixed trip count HALF_BAND (the compiler unrolls it)."""
    m = 2 * n
    band = np.zeros((m + HALF_BAND, 2 * HALF_BAND + 1))
    rhs = np.zeros(m + HALF_BAND)
    return band, rhs


@kernel
def band_factor(band, m):
    """LU-factor the leading m x m block of a SYMMETRIC band matrix in place, no pivoting.

    Symmetry gives U = D L^T, so only the upper band is eliminated (HALF_BAND (HALF_BAND + 1) / 2
    updates per row instead of HALF_BAND^2) and the multipliers L are stored below the diagonal;
    the assembled lower band is never read. Rows m .. m + HALF_BAND - 1 are identity padding (see
    band_storage). The matrix is dominated by c Xi plus the bond stiffness along the bonds; a zero
    or non-finite pivot returns False."""
    p = HALF_BAND
    for kk in range(m):
        piv = band[kk, p]
        if piv == 0.0 or not math.isfinite(piv):
            return False
        inv = 1.0 / piv
        for r in range(1, p + 1):
            fac = band[kk, p + r] * inv
            band[kk + r, p - r] = fac
            for cc in range(r, p + 1):
                band[kk + r, p - r + cc] -= fac * band[kk, p + cc]
    return True


@kernel
def band_lu_solve(band, rhs, m):
    """Solve with the factors of band_factor, rhs overwritten by the solution."""
    p = HALF_BAND
    for kk in range(m):
        x = rhs[kk]
        for r in range(1, p + 1):
            rhs[kk + r] -= band[kk + r, p - r] * x
    for kk in range(m - 1, -1, -1):
        acc = rhs[kk]
        for cc in range(1, p + 1):
            acc -= band[kk, p + cc] * rhs[kk + cc]
        rhs[kk] = acc / band[kk, p]
