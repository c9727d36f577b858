"""Resistive-force-theory drag per bead (numba).

f_i = -eta_i (xi_perp n n^T + xi_par t t^T) v_i, tangent t_i along r_{i+1} - r_{i-1}
(one-sided bond at the two ends). Friction coefficients per bead, at eta0.
"""
import math

from numba import njit


@njit(cache=True, inline="always")
def unit_tangent(pos, i):
    n = pos.shape[0]
    lo = i - 1 if i > 0 else 0
    hi = i + 1 if i < n - 1 else n - 1
    tx = pos[hi, 0] - pos[lo, 0]
    ty = pos[hi, 1] - pos[lo, 1]
    inv = 1.0 / math.sqrt(tx * tx + ty * ty)
    return tx * inv, ty * inv


@njit(cache=True)
def drag_forces(pos, vel, eta, xi_perp, xi_par, f):
    """f = RFT drag of every bead, f (N, 2) overwritten; eta (N,) in eta0."""
    for i in range(pos.shape[0]):
        tx, ty = unit_tangent(pos, i)
        vt = vel[i, 0] * tx + vel[i, 1] * ty
        vn = -vel[i, 0] * ty + vel[i, 1] * tx
        f[i, 0] = -eta[i] * (xi_par * vt * tx - xi_perp * vn * ty)
        f[i, 1] = -eta[i] * (xi_par * vt * ty + xi_perp * vn * tx)
