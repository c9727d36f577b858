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
from llvmlite import ir
from numba import types
from numba.extending import intrinsic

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


@kernel(inline="always")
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


@kernel
def bicubic_slopes(values, gx, gy, periodic):
    """(d/dgx, d/dgy) of :func:`bicubic` without its value (NaN at a non-finite point)."""
    if not (math.isfinite(gx) and math.isfinite(gy)):
        return math.nan, math.nan
    ny, nx = values.shape
    i, u = _grid_coordinate(gx, nx, periodic)
    j, v = _grid_coordinate(gy, ny, periodic)
    return _bicubic_slopes(values, gx, gy, periodic, _stencil(j, ny, periodic), _stencil(i, nx, periodic), u, v)


@kernel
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


@kernel(inline="always")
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


EXP_LIMIT = 1000.0
"""|x| beyond which :func:`fast_exp` evaluates at +-EXP_LIMIT instead (exp(-1000) = 0 and
exp(1000) = inf in float64, so the result is the same; keeps 2^k within the exponent range)."""
LOG2E = 1.4426950408889634
"""1 / ln 2, rounded to float64."""
LN2_HI = 6.93147180369123816490e-01
"""ln 2 to 32 significant bits (fdlibm's ln2_hi): k LN2_HI is exact for |k| < 2^21."""
LN2_LO = 1.90821492927058770002e-10
"""ln 2 - LN2_HI (fdlibm's ln2_lo): the Cody-Waite reduction's second constant."""
ROUND_SHIFT = 6755399441055744.0
"""1.5 * 2^52: (y + ROUND_SHIFT) - ROUND_SHIFT rounds y to the nearest integer for |y| < 2^51."""
EXP_BIAS = 1023
"""The float64 exponent bias."""
MANTISSA_BITS = 52
"""The float64 mantissa width (the exponent field starts at this bit)."""
EXP_C2, EXP_C3, EXP_C4, EXP_C5, EXP_C6, EXP_C7, EXP_C8, EXP_C9, EXP_C10, EXP_C11, EXP_C12, EXP_C13 = (
    1.0 / math.factorial(m) for m in range(2, 14))
"""The Taylor coefficients 1 / m! of exp, m = 2 .. 13 (the remainder r^14 / 14! < 5e-18 at |r| <= ln2 / 2)."""


@intrinsic
def _float_from_bits(typingctx, bits):
    """The float64 whose IEEE 754 bit pattern is the int64 ``bits`` (a bit cast, no conversion)."""
    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.DoubleType())
    return types.float64(types.int64), codegen


@kernel(inline="always")
def fast_exp(x):
    """exp(x), within 1 ulp (measured at most 0.91 ulp from the exact value, at most 1 ulp from libm's
    exp), without branches, so that a lane loop of it vectorises (libm's exp is a call). x = k ln2 + r
    with |r| <= ln2 / 2 (Cody-Waite: r = (x - k LN2_HI) - k LN2_LO), exp(r) = 1 + r + r^2 q(r) with q
    the Taylor polynomial to r^11 (Estrin's scheme), times 2^(k // 2) 2^(k - k // 2) built from the
    exponent bits (so that 2^k never leaves the exponent range; one rounding when the result is
    subnormal). exp(NaN) is that NaN, exp(+inf) = inf, exp(-inf) = 0, overflow gives inf and
    underflow 0 (or a subnormal)."""
    xr = x if x > -EXP_LIMIT else -EXP_LIMIT   # noqa: FURB136 (NaN -> -EXP_LIMIT, finite; restored at the end)
    xr = xr if xr < EXP_LIMIT else EXP_LIMIT     # noqa: FURB136 (selects, not min/max: no NaN rule to rely on)
    kf = (xr * LOG2E + ROUND_SHIFT) - ROUND_SHIFT
    hi = xr - kf * LN2_HI
    lo = kf * LN2_LO
    r = hi - lo
    r2 = r * r
    r4 = r2 * r2
    q = (((EXP_C2 + EXP_C3 * r) + (EXP_C4 + EXP_C5 * r) * r2)
         + (((EXP_C6 + EXP_C7 * r) + (EXP_C8 + EXP_C9 * r) * r2)
            + ((EXP_C10 + EXP_C11 * r) + (EXP_C12 + EXP_C13 * r) * r2) * r4) * r4)
    p = 1.0 + (hi + (r2 * q - lo))
    k = int(kf)
    k1 = k >> 1
    y = p * _float_from_bits((k1 + EXP_BIAS) << MANTISSA_BITS) * _float_from_bits((k - k1 + EXP_BIAS) << MANTISSA_BITS)
    return y if x == x else x  # noqa: PLR0124 (x is NaN)


@kernel
def bead_viscosity(kind, fp, grid, t, x, y, xcm, ycm):
    """eta / eta0 at (x, y) and time t of a swimmer centred at (xcm, ycm); ``grid`` its grid (GRID:
    :func:`fast_exp` of :func:`grid_log_viscosity`, as the integrators compute it)."""
    if kind == GRID:
        return fast_exp(grid_log_viscosity(grid, fp, x, y))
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
    """eta[i] = eta(r_i, t) / eta0 for one flagellum pos (N, 2); ``grid`` its grid (GRID: ln eta at
    every bead, then :func:`fast_exp` in place, a loop that vectorises)."""
    if kind == GRID:
        for i in range(pos.shape[0]):   # ln eta first (bicubic inlined), then a vectorised exp loop
            eta[i] = grid_log_viscosity(grid, fp, pos[i, 0], pos[i, 1])
        for i in range(pos.shape[0]):
            eta[i] = fast_exp(eta[i])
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


@kernel
def _gradient_field_eta(kind, fp, t, x, y, xc, yc):
    """(eta / eta0, d_x, d_y, floored) at (x, y) of a linear or comoving field, d its direction at t;
    ``floored``: the linear field is at its floor there (eta the floor, flat)."""
    dx, dy = direction_at(fp, t)
    if kind == COMOVING:
        return 1.0 + fp.alpha * ((x - xc) * dx + (y - yc) * dy), dx, dy, False
    eta = 1.0 + fp.alpha * (x * dx + y * dy)
    if eta <= fp.floor:
        return fp.floor, dx, dy, True
    return eta, dx, dy, False


@kernel
def gradient_point_log_viscosity(kind, fp, t, x, y, xc, yc):
    """(ln(eta / eta0), d/dx, d/dy of it) at (x, y) and time t (units 1 / L) in a field that is not a
    grid, of a swimmer centred at (xc, yc): what the orientation model samples along the body. A
    comoving field is eta0 at that centre; the linear field below its floor is flat."""
    if kind == UNIFORM:
        return 0.0, 0.0, 0.0
    if kind == EXPONENTIAL:
        dx, dy = direction_at(fp, t)
        return fp.alpha * (x * dx + y * dy), fp.alpha * dx, fp.alpha * dy
    eta, dx, dy, floored = _gradient_field_eta(kind, fp, t, x, y, xc, yc)
    if floored:
        return math.log(eta), 0.0, 0.0
    if eta <= 0.0:
        return math.nan, math.nan, math.nan
    return math.log(eta), fp.alpha * dx / eta, fp.alpha * dy / eta


@kernel
def gradient_point_log_gradient(kind, fp, t, x, y, xc, yc):
    """(d/dx, d/dy) of :func:`gradient_point_log_viscosity`, without the value (no logarithm)."""
    if kind == UNIFORM:
        return 0.0, 0.0
    if kind == EXPONENTIAL:
        dx, dy = direction_at(fp, t)
        return fp.alpha * dx, fp.alpha * dy
    eta, dx, dy, floored = _gradient_field_eta(kind, fp, t, x, y, xc, yc)
    if floored:
        return 0.0, 0.0
    if eta <= 0.0:
        return math.nan, math.nan
    return fp.alpha * dx / eta, fp.alpha * dy / eta


@kernel
def grid_point_log_viscosity(grid, fp, x, y):
    """(ln(eta / eta0), d/dx, d/dy of it) at (x, y) (units 1 / L) in a grid field of node values ``grid``."""
    value, sx, sy = bicubic_gradient(grid, (x - fp.x0) / fp.h, (y - fp.y0) / fp.h, fp.periodic != 0)
    return value, sx / fp.h, sy / fp.h


@kernel
def grid_point_log_gradient(grid, fp, x, y):
    """(d/dx, d/dy) of :func:`grid_point_log_viscosity`, without the value."""
    sx, sy = bicubic_slopes(grid, (x - fp.x0) / fp.h, (y - fp.y0) / fp.h, fp.periodic != 0)
    return sx / fp.h, sy / fp.h


@kernel
def point_log_viscosity(kind, fp, grid, t, x, y, xc, yc):
    """(ln(eta / eta0), d/dx, d/dy of it) at (x, y) and time t in any field (``grid`` the node values of
    a grid field): :func:`grid_point_log_viscosity` or :func:`gradient_point_log_viscosity`."""
    if kind == GRID:
        return grid_point_log_viscosity(grid, fp, x, y)
    return gradient_point_log_viscosity(kind, fp, t, x, y, xc, yc)
