"""Viscosity fields eta(r) / eta0 (numba), one swimmer's parameters ``fp`` a FIELD_DTYPE record.

kind UNIFORM: 1.
kind COMOVING (the paper): 1 + alpha (r - r_cm) . d, r_cm the instantaneous centre of mass.
kind LINEAR: max(floor, 1 + alpha r . d).
kind EXPONENTIAL: exp(alpha r . d).
d = (fp.dx, fp.dy) is the unit gradient direction; positions in L. The integrators skip the
viscosity update entirely for the uniform field (a branch per step, measured by ``viscogym
bench``). Specialising the kernels on ``kind`` with ``numba.literally`` was tried and made them 3x
slower.
"""
import numpy as np

from viscogym.physics.jit import kernel
from viscogym.physics.params import COMOVING, EXPONENTIAL, UNIFORM

CLIP_ETA = 1e-6
"""Lowest eta / eta0 drawn by :func:`log_viscosity_grid` (a comoving field is negative far away)."""


@kernel(inline="always")
def bead_viscosity(kind, fp, x, y, xcm, ycm):
    """eta / eta0 at (x, y) of a swimmer centred at (xcm, ycm)."""
    if kind == UNIFORM:
        return 1.0
    s = x * fp.dx + y * fp.dy
    if kind == COMOVING:
        return 1.0 + fp.alpha * (s - (xcm * fp.dx + ycm * fp.dy))
    if kind == EXPONENTIAL:
        return np.exp(fp.alpha * s)
    return max(fp.floor, 1.0 + fp.alpha * s)


@kernel(inline="always")
def centre_of_mass(pos):
    n = pos.shape[0]
    xc = 0.0
    yc = 0.0
    for i in range(n):
        xc += pos[i, 0]
        yc += pos[i, 1]
    return xc / n, yc / n


@kernel
def fill_viscosity(kind, fp, pos, eta):
    """eta[i] = eta(r_i) / eta0 for one flagellum pos (N, 2)."""
    xc, yc = centre_of_mass(pos)
    for i in range(pos.shape[0]):
        eta[i] = bead_viscosity(kind, fp, pos[i, 0], pos[i, 1], xc, yc)


@kernel
def log_viscosity_at(kind, fp, x, y):
    """ln(eta / eta0) at an absolute point; 0 for the comoving field (the swimmer's own centre).
    The exponential field's logarithm is taken exactly (no overflow)."""
    if kind == UNIFORM or kind == COMOVING:
        return 0.0
    if kind == EXPONENTIAL:
        return fp.alpha * (x * fp.dx + y * fp.dy)
    return np.log(bead_viscosity(kind, fp, x, y, x, y))


@kernel
def log_viscosity_points(field, idx, xy, out):
    """out[j] = ln(eta / eta0) at xy[j] in the field of swimmer idx[j]."""
    for j in range(xy.shape[0]):
        out[j] = log_viscosity_at(field.kind, field.params[idx[j]], xy[j, 0], xy[j, 1])


@kernel
def log_viscosity_grid(field, i, xs, ys, xcm, ycm, out):
    """out[j, m] = ln(eta / eta0) at (xs[m], ys[j]) in the field of swimmer i, centred at (xcm, ycm)
    (a comoving field is evaluated relative to that centre; eta below CLIP_ETA is clipped)."""
    kind = field.kind
    fp = field.params[i]
    for j in range(ys.shape[0]):
        for m in range(xs.shape[0]):
            if kind == EXPONENTIAL:
                out[j, m] = fp.alpha * (xs[m] * fp.dx + ys[j] * fp.dy)
            else:
                out[j, m] = np.log(max(CLIP_ETA, bead_viscosity(kind, fp, xs[m], ys[j], xcm, ycm)))
