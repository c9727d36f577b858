"""Viscosity fields eta(r) / eta0, evaluated per bead (numba).

kind 0 uniform: 1.
kind 1 comoving (the paper): 1 + alpha (r - r_cm) . d, r_cm the instantaneous centre of mass.
kind 2 linear: max(floor, 1 + alpha r . d).
kind 3 exponential: exp(alpha r . d).
``fpar`` = [alpha, dx, dy, floor]; positions in L. The integrators skip the viscosity update
entirely for the uniform field (a branch per step, measured by ``viscogym bench``). Specialising
the kernels on ``kind`` with ``numba.literally`` was tried and made them 3x slower.
"""
import numpy as np
from numba import njit


@njit(cache=True, inline="always")
def bead_viscosity(kind, fpar, x, y, xcm, ycm):
    if kind == 0:
        return 1.0
    s = x * fpar[1] + y * fpar[2]
    if kind == 1:
        return 1.0 + fpar[0] * (s - (xcm * fpar[1] + ycm * fpar[2]))
    if kind == 2:
        return max(fpar[3], 1.0 + fpar[0] * s)
    return np.exp(fpar[0] * s)


@njit(cache=True)
def viscosity_at(kind, fpar, x, y):
    """eta / eta0 at an absolute point (comoving: the swimmer's own centre, i.e. 1)."""
    return bead_viscosity(kind, fpar, x, y, x, y)


@njit(cache=True, inline="always")
def centre_of_mass(pos):
    n = pos.shape[0]
    xc = 0.0
    yc = 0.0
    for i in range(n):
        xc += pos[i, 0]
        yc += pos[i, 1]
    return xc / n, yc / n


@njit(cache=True)
def fill_viscosity(kind, fpar, pos, eta):
    """eta[i] = eta(r_i) / eta0 for one flagellum pos (N, 2)."""
    xc, yc = centre_of_mass(pos)
    for i in range(pos.shape[0]):
        eta[i] = bead_viscosity(kind, fpar, pos[i, 0], pos[i, 1], xc, yc)
