"""Viscosity fields eta(r, t) / eta0 (numba), one swimmer's parameters ``fp`` a FIELD_DTYPE record.

kind UNIFORM: 1.
kind COMOVING (the paper): 1 + alpha (r - r_cm) . d, r_cm the instantaneous centre of mass.
kind LINEAR: max(floor, 1 + alpha r . d).
kind EXPONENTIAL: exp(alpha r . d).
kind GRID: exp(g(r)), g the bicubic (Catmull-Rom) interpolant of ln eta at the nodes of a grid.
d(t) = (fp.dx, fp.dy) rotated by fp.rate * t is the unit gradient direction; positions in L, t in
tau. The integrators skip the viscosity update entirely for the uniform field (a branch per step,
measured by ``viscogym bench``). Specialising the kernels on ``kind`` with ``numba.literally`` was
tried and made them 3x slower.

The grid interpolant reproduces the node values and any field whose ln eta is linear or quadratic
in x and y, has a continuous gradient inside the grid, and converges as h^3. Boundary rule: a
periodic grid repeats with period (nx h, ny h); a clamped grid continues beyond its edge with the
value at the nearest edge point (flat outside, continuous across the edge).
"""
import math

import numpy as np

from viscogym.physics.jit import kernel
from viscogym.physics.params import COMOVING, EXPONENTIAL, GRID, UNIFORM

CLIP_ETA = 1e-6
"""Lowest eta / eta0 drawn by :func:`log_viscosity_grid` (a comoving field is negative far away)."""


@kernel(inline="always")
def direction_at(fp, t):
    """The unit gradient direction (dx, dy) at time t (tau)."""
    if fp.rate == 0.0:
        return fp.dx, fp.dy
    c = math.cos(fp.rate * t)
    s = math.sin(fp.rate * t)
    return fp.dx * c - fp.dy * s, fp.dx * s + fp.dy * c


@kernel(inline="always")
def _catmull_rom(u):
    """Weights of the nodes -1, 0, 1, 2 at the fraction u in [0, 1] between nodes 0 and 1."""
    u2 = u * u
    u3 = u2 * u
    return (0.5 * (-u3 + 2.0 * u2 - u), 0.5 * (3.0 * u3 - 5.0 * u2 + 2.0),
            0.5 * (-3.0 * u3 + 4.0 * u2 + u), 0.5 * (u3 - u2))


@kernel(inline="always")
def _node(i, n, periodic):
    """Node index i of an axis of n nodes under the boundary rule (wrapped or clamped)."""
    if periodic:
        return i % n
    return min(max(i, 0), n - 1)


@kernel(inline="always")
def _grid_coordinate(g, n, periodic):
    """(node index, fraction) of the grid coordinate g (in units of h from node 0)."""
    if periodic:
        g -= n * math.floor(g / n)
    else:
        g = min(max(g, 0.0), n - 1.0)
    i = min(int(math.floor(g)), n - 1)
    return i, g - i


@kernel(inline="always")
def _catmull_rom_slope(u):
    """d/du of the weights of :func:`_catmull_rom`."""
    u2 = u * u
    return (0.5 * (-3.0 * u2 + 4.0 * u - 1.0), 0.5 * (9.0 * u2 - 10.0 * u),
            0.5 * (-9.0 * u2 + 8.0 * u + 1.0), 0.5 * (3.0 * u2 - 2.0 * u))


@kernel(inline="always")
def _bicubic_sum(values, rows, cols, wu, wv):
    """sum over the 4 x 4 nodes rows x cols of values[row, col] wv[row] wu[col]."""
    u0, u1, u2, u3 = wu
    v0, v1, v2, v3 = wv
    c0, c1, c2, c3 = cols
    r0, r1, r2, r3 = rows
    return (v0 * (u0 * values[r0, c0] + u1 * values[r0, c1] + u2 * values[r0, c2] + u3 * values[r0, c3])
            + v1 * (u0 * values[r1, c0] + u1 * values[r1, c1] + u2 * values[r1, c2] + u3 * values[r1, c3])
            + v2 * (u0 * values[r2, c0] + u1 * values[r2, c1] + u2 * values[r2, c2] + u3 * values[r2, c3])
            + v3 * (u0 * values[r3, c0] + u1 * values[r3, c1] + u2 * values[r3, c2] + u3 * values[r3, c3]))


@kernel(inline="always")
def _stencil(i, n, periodic):
    """The node indices i - 1 .. i + 2 of an axis of n nodes under the boundary rule."""
    return _node(i - 1, n, periodic), i, _node(i + 1, n, periodic), _node(i + 2, n, periodic)


@kernel
def bicubic(values, gx, gy, periodic):
    """The Catmull-Rom interpolant of the node values ``values`` (ny, nx) at the grid coordinates
    (gx, gy) (in node spacings from node [0, 0]); clamped (the nearest edge value) or periodic
    beyond the edge (NaN at a non-finite point)."""
    if not (math.isfinite(gx) and math.isfinite(gy)):
        return math.nan
    ny, nx = values.shape
    i, u = _grid_coordinate(gx, nx, periodic)
    j, v = _grid_coordinate(gy, ny, periodic)
    return _bicubic_sum(values, _stencil(j, ny, periodic), _stencil(i, nx, periodic), _catmull_rom(u),
                        _catmull_rom(v))


@kernel(inline="always")
def _bicubic_slopes(values, gx, gy, periodic, rows, cols, u, v):
    """(d/dgx, d/dgy) of :func:`bicubic` at the stencil rows x cols and fractions u, v (0 beyond a
    clamped edge)."""
    ny, nx = values.shape
    sx = _bicubic_sum(values, rows, cols, _catmull_rom_slope(u), _catmull_rom(v))
    sy = _bicubic_sum(values, rows, cols, _catmull_rom(u), _catmull_rom_slope(v))
    if not periodic:
        if not 0.0 <= gx <= nx - 1.0:
            sx = 0.0
        if not 0.0 <= gy <= ny - 1.0:
            sy = 0.0
    return sx, sy


@kernel(inline="always")
def bicubic_slopes(values, gx, gy, periodic):
    """(d/dgx, d/dgy) of :func:`bicubic` without its value (NaN at a non-finite point)."""
    if not (math.isfinite(gx) and math.isfinite(gy)):
        return math.nan, math.nan
    ny, nx = values.shape
    i, u = _grid_coordinate(gx, nx, periodic)
    j, v = _grid_coordinate(gy, ny, periodic)
    return _bicubic_slopes(values, gx, gy, periodic, _stencil(j, ny, periodic), _stencil(i, nx, periodic), u, v)


@kernel(inline="always")
def bicubic_gradient(values, gx, gy, periodic):
    """(value, d/dgx, d/dgy) of :func:`bicubic`; the slope is 0 beyond a clamped edge (NaN at a
    non-finite point)."""
    if not (math.isfinite(gx) and math.isfinite(gy)):
        return math.nan, math.nan, math.nan
    ny, nx = values.shape
    i, u = _grid_coordinate(gx, nx, periodic)
    j, v = _grid_coordinate(gy, ny, periodic)
    rows, cols = _stencil(j, ny, periodic), _stencil(i, nx, periodic)
    value = _bicubic_sum(values, rows, cols, _catmull_rom(u), _catmull_rom(v))
    sx, sy = _bicubic_slopes(values, gx, gy, periodic, rows, cols, u, v)
    return value, sx, sy


@kernel
def grid_log_viscosity(grid, fp, x, y):
    """ln(eta / eta0) at (x, y) from the node values ``grid`` (ny, nx) of a grid field (NaN at a
    non-finite point)."""
    return bicubic(grid, (x - fp.x0) / fp.h, (y - fp.y0) / fp.h, fp.periodic != 0)


@kernel(inline="always")
def _gradient_viscosity(kind, fp, dx, dy, x, y, xcm, ycm):
    """eta / eta0 at (x, y) in a gradient field (not GRID) along (dx, dy), swimmer centred at (xcm, ycm)."""
    if kind == UNIFORM:
        return 1.0
    s = x * dx + y * dy
    if kind == COMOVING:
        return 1.0 + fp.alpha * (s - (xcm * dx + ycm * dy))
    if kind == EXPONENTIAL:
        return np.exp(fp.alpha * s)
    return max(fp.floor, 1.0 + fp.alpha * s)


@kernel
def bead_viscosity(kind, fp, grid, t, x, y, xcm, ycm):
    """eta / eta0 at (x, y) and time t of a swimmer centred at (xcm, ycm); ``grid`` its grid (GRID)."""
    if kind == GRID:
        return math.exp(grid_log_viscosity(grid, fp, x, y))
    dx, dy = direction_at(fp, t)
    return _gradient_viscosity(kind, fp, dx, dy, x, y, xcm, ycm)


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
def fill_viscosity(kind, fp, grid, t, pos, eta):
    """eta[i] = eta(r_i, t) / eta0 for one flagellum pos (N, 2); ``grid`` its grid (GRID)."""
    if kind == GRID:
        for i in range(pos.shape[0]):
            eta[i] = math.exp(grid_log_viscosity(grid, fp, pos[i, 0], pos[i, 1]))
        return
    dx, dy = direction_at(fp, t)
    xc, yc = centre_of_mass(pos)
    for i in range(pos.shape[0]):
        eta[i] = _gradient_viscosity(kind, fp, dx, dy, pos[i, 0], pos[i, 1], xc, yc)


@kernel
def log_viscosity_at(field, i, t, x, y):
    """ln(eta / eta0) at an absolute point and time t in the field of swimmer i; 0 for the
    comoving field (the swimmer's own centre). The exponential field's logarithm is taken exactly
    (no overflow)."""
    kind = field.kind
    fp = field.params[i]
    if kind == UNIFORM or kind == COMOVING:
        return 0.0
    if kind == GRID:
        return grid_log_viscosity(field.grids[fp.grid], fp, x, y)
    dx, dy = direction_at(fp, t)
    if kind == EXPONENTIAL:
        return fp.alpha * (x * dx + y * dy)
    return np.log(_gradient_viscosity(kind, fp, dx, dy, x, y, x, y))


@kernel
def log_viscosity_points(field, idx, t, xy, out):
    """out[j] = ln(eta / eta0) at xy[j] and time t[j] in the field of swimmer idx[j]."""
    for j in range(xy.shape[0]):
        out[j] = log_viscosity_at(field, idx[j], t[j], xy[j, 0], xy[j, 1])


@kernel
def log_viscosity_grid(field, i, t, xs, ys, xcm, ycm, out):
    """out[j, m] = ln(eta / eta0) at (xs[m], ys[j]) and time t in the field of swimmer i, centred at
    (xcm, ycm) (a comoving field is evaluated relative to that centre; eta below CLIP_ETA is clipped)."""
    kind = field.kind
    fp = field.params[i]
    dx, dy = direction_at(fp, t)
    grid = field.grids[fp.grid]
    for j in range(ys.shape[0]):
        for m in range(xs.shape[0]):
            if kind == GRID:
                out[j, m] = grid_log_viscosity(grid, fp, xs[m], ys[j])
            elif kind == EXPONENTIAL:
                out[j, m] = fp.alpha * (xs[m] * dx + ys[j] * dy)
            else:
                out[j, m] = np.log(max(CLIP_ETA, _gradient_viscosity(kind, fp, dx, dy, xs[m], ys[j], xcm, ycm)))


@kernel(inline="always")
def _gradient_field_eta(kind, fp, t, x, y, xc, yc):
    """(eta / eta0, d_x, d_y) at (x, y) of a linear or comoving field (d its direction at t; eta the
    floor where the linear field is floored, flagged by a NaN direction)."""
    dx, dy = direction_at(fp, t)
    if kind == COMOVING:
        return 1.0 + fp.alpha * ((x - xc) * dx + (y - yc) * dy), dx, dy
    eta = 1.0 + fp.alpha * (x * dx + y * dy)
    if eta <= fp.floor:
        return fp.floor, math.nan, math.nan
    return eta, dx, dy


@kernel(inline="always")
def gradient_point_log_viscosity(kind, fp, t, x, y, xc, yc):
    """(ln(eta / eta0), d/dx, d/dy of it) at (x, y) and time t (units 1 / L) in a field that is not a
    grid, of a swimmer centred at (xc, yc): what the orientation model samples along the body. A
    comoving field is eta0 at that centre; the linear field below its floor is flat."""
    if kind == UNIFORM:
        return 0.0, 0.0, 0.0
    if kind == EXPONENTIAL:
        dx, dy = direction_at(fp, t)
        return fp.alpha * (x * dx + y * dy), fp.alpha * dx, fp.alpha * dy
    eta, dx, dy = _gradient_field_eta(kind, fp, t, x, y, xc, yc)
    if math.isnan(dx):
        return math.log(eta), 0.0, 0.0
    if eta <= 0.0:
        return math.nan, math.nan, math.nan
    return math.log(eta), fp.alpha * dx / eta, fp.alpha * dy / eta


@kernel(inline="always")
def gradient_point_log_gradient(kind, fp, t, x, y, xc, yc):
    """(d/dx, d/dy) of :func:`gradient_point_log_viscosity`, without the value (no logarithm)."""
    if kind == UNIFORM:
        return 0.0, 0.0
    if kind == EXPONENTIAL:
        dx, dy = direction_at(fp, t)
        return fp.alpha * dx, fp.alpha * dy
    eta, dx, dy = _gradient_field_eta(kind, fp, t, x, y, xc, yc)
    if math.isnan(dx):
        return 0.0, 0.0
    if eta <= 0.0:
        return math.nan, math.nan
    return fp.alpha * dx / eta, fp.alpha * dy / eta


@kernel(inline="always")
def grid_point_log_viscosity(grid, fp, x, y):
    """(ln(eta / eta0), d/dx, d/dy of it) at (x, y) (units 1 / L) in a grid field of node values ``grid``."""
    value, sx, sy = bicubic_gradient(grid, (x - fp.x0) / fp.h, (y - fp.y0) / fp.h, fp.periodic != 0)
    return value, sx / fp.h, sy / fp.h


@kernel(inline="always")
def grid_point_log_gradient(grid, fp, x, y):
    """(d/dx, d/dy) of :func:`grid_point_log_viscosity`, without the value."""
    sx, sy = bicubic_slopes(grid, (x - fp.x0) / fp.h, (y - fp.y0) / fp.h, fp.periodic != 0)
    return sx / fp.h, sy / fp.h


@kernel(inline="always")
def point_log_viscosity(kind, fp, grid, t, x, y, xc, yc):
    """(ln(eta / eta0), d/dx, d/dy of it) at (x, y) and time t in any field (``grid`` the node values of
    a grid field): :func:`grid_point_log_viscosity` or :func:`gradient_point_log_viscosity`."""
    if kind == GRID:
        return grid_point_log_viscosity(grid, fp, x, y)
    return gradient_point_log_viscosity(kind, fp, t, x, y, xc, yc)
