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


@njit(cache=True)
def log_viscosity_at(kind, fpar, x, y):
    """ln(eta / eta0) at an absolute point; 0 for the comoving field (the swimmer's own centre).
    The exponential field's logarithm is taken exactly (no overflow)."""
    if kind == 0 or kind == 1:
        return 0.0
    if kind == 3:
        return fpar[0] * (x * fpar[1] + y * fpar[2])
    return np.log(viscosity_at(kind, fpar, x, y))


@njit(cache=True)
def log_viscosity_points(kind, fpar, xy, out):
    """out[i] = ln(eta / eta0) at xy[i] in the field fpar[i] (one field per swimmer)."""
    for i in range(xy.shape[0]):
        out[i] = log_viscosity_at(kind, fpar[i], xy[i, 0], xy[i, 1])


@njit(cache=True)
def log_viscosity_grid(kind, fpar, xs, ys, xcm, ycm, out):
    """out[j, i] = ln(eta / eta0) at (xs[i], ys[j]) around a swimmer centred at (xcm, ycm) (a
    comoving field is evaluated relative to that centre; its non-positive region is clipped)."""
    for j in range(ys.shape[0]):
        for i in range(xs.shape[0]):
            if kind == 3:
                out[j, i] = fpar[0] * (xs[i] * fpar[1] + ys[j] * fpar[2])
            else:
                out[j, i] = np.log(max(1e-6, bead_viscosity(kind, fpar, xs[i], ys[j], xcm, ycm)))
