"""The orientation model: a self-propelled particle that goes where the bead chain goes (numba).

A swimmer is its centre r and its polarity angle theta (the beat-averaged angle of the chain):

    d theta / dt = Omega0 + Omega1 L (P x grad ln eta) . e_z = Omega0 + Omega1 (cos theta g_y - sin theta g_x)
    d r / dt     = v (cos(theta + phi), sin(theta + phi))

with g = grad ln eta averaged over the body (:func:`body_gradient`) and the rates Omega0, Omega1, v and phi (the drift angle between the
velocity and the polarity) of the bead chain at the swimmer's C0 and local sperm number
Sp^4_eff = Sp^4 eta(r) / eta0, interpolated (Catmull-Rom, clamped) in the calibration table
:class:`~viscogym.physics.params.Rates`. A swimmer just reset (a straight rod) first turns by the chain's start turn, the turn of its
polarity while the beat develops. Explicit midpoint steps of dt; rotational noise is a kick
of variance 2 D_r dt after each step from the swimmer's splitmix64 stream, as on the bead chain.
C0 is held within a call, so the table is interpolated in C0 once per call and swimmer
(:func:`collapse_c0`) and in sigma at each evaluation (:func:`line_rates`), the same sums as
:func:`rates_at`. Units: L, tau, rad.
"""
import math

import numpy as np
from numba import prange, types
from numba.extending import overload

from viscogym.physics.fields import (_catmull_rom, _grid_coordinate, _stencil, gradient_point_log_gradient,
                                     gradient_point_log_viscosity, grid_point_log_gradient, grid_point_log_viscosity,
                                     point_log_viscosity)
from viscogym.physics.forces import _cos_sin_small
from viscogym.physics.jit import kernel
from viscogym.physics.noise import next_normal
from viscogym.physics.params import EXPONENTIAL, GRID, UNIFORM
from viscogym.physics.sampling import NON_FINITE, OK, run_range_status

INV_LN10 = 1.0 / math.log(10.0)
U = np.uint64


@kernel(inline="always")
def _table_coordinate(value, first, step, n):
    """The padded table's coordinate of ``value``, clamped to its n interior nodes (1 .. n - 2)."""
    return min(max((value - first) / step, 0.0), n - 3.0) + 1.0


@kernel(inline="always")
def _plane(values, k, rows, cols, wu, wv):
    """Plane k of the table at the 4 x 4 nodes rows x cols with the weights wu (columns), wv (rows)
    (indices unsigned: numba then emits no negative-index wraparound)."""
    u0, u1, u2, u3 = wu
    c0, c1, c2, c3 = U(cols[0]), U(cols[1]), U(cols[2]), U(cols[3])
    kk = U(k)
    acc = 0.0
    for m in range(4):
        r = U(rows[m])
        acc += wv[m] * (u0 * values[kk, r, c0] + u1 * values[kk, r, c1] + u2 * values[kk, r, c2]
                        + u3 * values[kk, r, c3])
    return acc


@kernel(inline="always")
def _table_weights(rates, c0, sigma):
    """The stencil (rows, cols) and weights (wu, wv) of the table at C0 L = c0, sigma = log10 Sp^4_eff."""
    n_sigma, n_c0 = rates.values.shape[1], rates.values.shape[2]
    i, u = _grid_coordinate(_table_coordinate(c0, rates.c0_min, rates.c0_step, n_c0), n_c0, False)
    j, v = _grid_coordinate(_table_coordinate(sigma, rates.sigma_min, rates.sigma_step, n_sigma), n_sigma, False)
    return _stencil(j, n_sigma, False), _stencil(i, n_c0, False), _catmull_rom(u), _catmull_rom(v)


@kernel(inline="always")
def rates_at(rates, c0, sigma):
    """(Omega0, Omega1, v, phi) at C0 L = c0 and sigma = log10 Sp^4_eff from the table ``rates``
    (Catmull-Rom; exact for rates bilinear in C0 and sigma; the edge value beyond the edges)."""
    rows, cols, wu, wv = _table_weights(rates, c0, sigma)
    values = rates.values
    return (_plane(values, 0, rows, cols, wu, wv), _plane(values, 1, rows, cols, wu, wv),
            _plane(values, 2, rows, cols, wu, wv), _plane(values, 3, rows, cols, wu, wv))


@kernel(inline="always")
def start_turn_at(rates, c0, sigma):
    """The start turn (rad) of the table at C0 L = c0 and sigma."""
    rows, cols, wu, wv = _table_weights(rates, c0, sigma)
    return _plane(rates.values, 4, rows, cols, wu, wv)


BODY_REACH = 0.5
"""The body points where the gradient is sampled: the centre and BODY_REACH L ahead and behind."""


@kernel
def _simpson(centre, ahead, behind):
    """The body average of a quantity sampled at the centre and BODY_REACH L ahead and behind."""
    return (ahead + 4.0 * centre + behind) / 6.0


@kernel
def gradient_field_body(site, t, x, y, px, py):
    """:func:`body_gradient` in a field that is not a grid, site = (kind, fp)."""
    kind, fp = site
    log_eta, gx, gy = gradient_point_log_viscosity(kind, fp, t, x, y, x, y)
    if kind == UNIFORM or kind == EXPONENTIAL:
        return log_eta, gx, gy
    hx, hy = BODY_REACH * px, BODY_REACH * py
    ax, ay = gradient_point_log_gradient(kind, fp, t, x + hx, y + hy, x, y)
    bx, by = gradient_point_log_gradient(kind, fp, t, x - hx, y - hy, x, y)
    return log_eta, _simpson(gx, ax, bx), _simpson(gy, ay, by)


@kernel
def grid_field_body(site, t, x, y, px, py):
    """:func:`body_gradient` in a grid field, site = (fp, node values)."""
    fp, grid = site
    log_eta, gx, gy = grid_point_log_viscosity(grid, fp, x, y)
    hx, hy = BODY_REACH * px, BODY_REACH * py
    ax, ay = grid_point_log_gradient(grid, fp, x + hx, y + hy)
    bx, by = grid_point_log_gradient(grid, fp, x - hx, y - hy)
    return log_eta, _simpson(gx, ax, bx), _simpson(gy, ay, by)


def field_body(site, t, x, y, px, py):
    """:func:`grid_field_body` for site = (fp, node values), else :func:`gradient_field_body`, chosen
    when compiled (by the site's type): the step loop of a field that is not a grid then touches no
    array, which keeps numba's reference counting out of it (a third of its time in the linear field)."""
    raise NotImplementedError("compiled code only")


@overload(field_body)
def _field_body(site, t, x, y, px, py):
    if isinstance(site[1], types.Array):
        return lambda site, t, x, y, px, py: grid_field_body(site, t, x, y, px, py)
    return lambda site, t, x, y, px, py: gradient_field_body(site, t, x, y, px, py)


@kernel
def body_gradient(kind, fp, grid, t, x, y, px, py):
    """(ln eta at the centre (x, y), and grad ln eta averaged over the body (Simpson's weights at the
    centre and BODY_REACH L along the polarity (px, py) either side)): the chain turns with the
    viscosity contrast across its length, which differs from the centre's gradient where the field
    bends on the scale of L (the linear field's floor, a landscape's patches)."""
    if kind == GRID:
        return grid_field_body((fp, grid), t, x, y, px, py)
    return gradient_field_body((kind, fp), t, x, y, px, py)


def comoving_body_gradient(alpha, along):
    """The body-averaged |grad ln eta| of :func:`body_gradient` in the comoving field alpha, for a
    polarity whose component along the gradient is ``along`` (numpy; the calibration's regressor)."""
    a = BODY_REACH * alpha * along
    return alpha * (4.0 + 1.0 / (1.0 + a) + 1.0 / (1.0 - a)) / 6.0


@kernel
def collapse_c0(rates, c0, line):
    """line[k, j] = the table's plane k (k < 4: the rates) interpolated in C0 at C0 L = c0, row j:
    the first half of :func:`rates_at`, done once per call (C0 is fixed within a call)."""
    n_c0 = rates.values.shape[2]
    i, u = _grid_coordinate(_table_coordinate(c0, rates.c0_min, rates.c0_step, n_c0), n_c0, False)
    cols = _stencil(i, n_c0, False)
    u0, u1, u2, u3 = _catmull_rom(u)
    c_0, c_1, c_2, c_3 = U(cols[0]), U(cols[1]), U(cols[2]), U(cols[3])
    values = rates.values
    for k in range(line.shape[0]):
        kk = U(k)
        for j in range(line.shape[1]):
            r = U(j)
            line[kk, r] = (u0 * values[kk, r, c_0] + u1 * values[kk, r, c_1] + u2 * values[kk, r, c_2]
                           + u3 * values[kk, r, c_3])


@kernel
def _line_value(line, k, rows, wv):
    """Row k of a collapsed table interpolated at the rows ``rows`` with the weights wv (the sum of
    :func:`_plane`, term by term: the same result to the bit)."""
    kk = U(k)
    acc = 0.0
    for m in range(4):
        acc += wv[m] * line[kk, U(rows[m])]
    return acc


@kernel
def line_rates(rates, line, sigma):
    """(Omega0, Omega1, v, phi) at sigma = log10 Sp^4_eff from the table collapsed at the swimmer's
    C0 (:func:`collapse_c0`): :func:`rates_at`, to the bit."""
    n_sigma = line.shape[1]
    j, v = _grid_coordinate(_table_coordinate(sigma, rates.sigma_min, rates.sigma_step, n_sigma), n_sigma, False)
    rows, wv = _stencil(j, n_sigma, False), _catmull_rom(v)
    return (_line_value(line, 0, rows, wv), _line_value(line, 1, rows, wv), _line_value(line, 2, rows, wv),
            _line_value(line, 3, rows, wv))


@kernel
def _motion(rates4, gx, gy, c, s):
    """(d theta/dt, dx/dt, dy/dt) of a swimmer with polarity (c, s) = (cos, sin) theta, its body-averaged
    grad ln eta (gx, gy) and its rates (Omega0, Omega1, v, phi)."""
    omega0, omega1, speed, drift = rates4
    turn = omega0 + omega1 * (c * gy - s * gx)
    cd, sd = _cos_sin_small(drift)      # the drift angle is small (|phi| < 0.1 rad): a series, not libm
    return turn, speed * (c * cd - s * sd), speed * (s * cd + c * sd)


@kernel
def _rotated(c, s, angle):
    """(cos, sin) of theta + angle from (c, s) = (cos, sin) theta (a series for the small angle)."""
    ca, sa = _cos_sin_small(angle)
    return c * ca - s * sa, s * ca + c * sa


@kernel
def _midpoint_run(rates, line, field, site, noise, steps, state, rec, bi, per_step):
    """Swimmer bi's midpoint steps (:func:`orientation_advance`) in its ``field``, sampled through
    ``site`` (:func:`field_body`); a uniform field's rates are looked up once. Each group of
    steps.steps_per_sample steps records ``per_step`` samples (one of the two is 1): the last at the
    group's end, the others on the straight line from its start (a step turns the heading by less
    than 0.1 rad)."""
    uniform = field.kind == UNIFORM
    dt = steps.dt
    half = 0.5 * dt
    kick = math.sqrt(2.0 * noise.rotational_diffusion * dt)
    x, y, th = state.xy[bi, 0], state.xy[bi, 1], state.theta[bi]
    k0 = round(state.t[bi] / dt)
    turn, speed, cd, sd = 0.0, 0.0, 1.0, 0.0
    if uniform:
        turn, _, speed, drift = line_rates(rates, line, rates.log10_sp4)
        cd, sd = _cos_sin_small(drift)
    step = 0
    for group in range(steps.n_samples // per_step):
        x0, y0, th0 = x, y, th
        for _ in range(steps.steps_per_sample):
            c, s = math.cos(th), math.sin(th)
            if uniform:       # circles: the midpoint turns at the same rate
                c2, s2 = _rotated(c, s, half * turn)
                th += dt * turn
                x += dt * (speed * (c2 * cd - s2 * sd))
                y += dt * (speed * (s2 * cd + c2 * sd))
            else:
                # the field first, then the table (array reads outside the field's branches keep
                # numba's reference counting out of the loop)
                t = (k0 + step) * dt
                log_eta, gx, gy = field_body(site, t, x, y, c, s)
                rates4 = line_rates(rates, line, rates.log10_sp4 + log_eta * INV_LN10)
                a1, x1, y1 = _motion(rates4, gx, gy, c, s)
                c2, s2 = _rotated(c, s, half * a1)
                xm, ym = x + half * x1, y + half * y1
                log_eta, gx, gy = field_body(site, t + half, xm, ym, c2, s2)
                rates4 = line_rates(rates, line, rates.log10_sp4 + log_eta * INV_LN10)
                a2, x2, y2 = _motion(rates4, gx, gy, c2, s2)
                th += dt * a2
                x += dt * x2
                y += dt * y2
            step += 1
            if kick > 0.0:
                th += kick * next_normal(state.rng, bi)
        if not math.isfinite(x + y + th):
            rec.status[bi] = NON_FINITE
            return
        state.xy[bi, 0], state.xy[bi, 1], state.theta[bi] = x, y, th
        state.t[bi] = (k0 + step) * dt
        st = run_range_status(field, bi, state.t[bi], state.xy[bi:bi + 1])
        if st != OK:
            rec.status[bi] = st
            return
        for j in range(per_step - 1):
            f = (j + 1.0) / per_step
            si = group * per_step + j
            rec.theta[bi, si] = th0 + f * (th - th0)
            rec.com[bi, si, 0] = x0 + f * (x - x0)
            rec.com[bi, si, 1] = y0 + f * (y - y0)
        si = group * per_step + per_step - 1
        rec.theta[bi, si] = th
        rec.com[bi, si, 0] = x
        rec.com[bi, si, 1] = y


@kernel
def _advance_swimmer(rates, field, noise, steps, state, rec, bi, line, per_step):
    """Swimmer bi's share of :func:`orientation_advance` (``line`` scratch for its collapsed table)."""
    kind = field.kind
    fp = field.params[bi]
    grid = field.grids[fp.grid]
    c0 = state.c0[bi]
    if state.fresh[bi]:        # a straight rod turns while its beat starts
        x, y = state.xy[bi, 0], state.xy[bi, 1]
        log_eta, _, _ = point_log_viscosity(kind, fp, grid, state.t[bi], x, y, x, y)
        state.theta[bi] += start_turn_at(rates, c0, rates.log10_sp4 + log_eta * INV_LN10)
        state.fresh[bi] = 0
    collapse_c0(rates, c0, line)
    if kind == GRID:
        _midpoint_run(rates, line, field, (fp, grid), noise, steps, state, rec, bi, per_step)
    else:
        _midpoint_run(rates, line, field, (kind, fp), noise, steps, state, rec, bi, per_step)


ORIENTATION_CHUNK = 64
"""Swimmers per parallel work item of :func:`orientation_advance` (a few microseconds each)."""


@kernel(parallel=True)
def orientation_advance(rates, field, noise, steps, state, rec, per_step=1):
    """Advance every swimmer whose ``rec.status`` is OK by steps.n_samples * steps.steps_per_sample
    / ``per_step`` midpoint steps of steps.dt, in place, recording its angle and centre after every
    steps_per_sample steps, or ``per_step`` samples per step (interpolated along the step). A
    swimmer whose state turns non-finite, or whose centre leaves the position or viscosity range, stops with
    that status (the state of its last good sample kept). Parallel over the batch, in chunks of
    ORIENTATION_CHUNK swimmers (each with its scratch line); each swimmer is stepped by one thread,
    so the results do not depend on the threads."""
    n = state.xy.shape[0]
    for chunk in prange((n + ORIENTATION_CHUNK - 1) // ORIENTATION_CHUNK):
        line = np.empty((4, rates.values.shape[1]))
        for bi in range(chunk * ORIENTATION_CHUNK, min(n, (chunk + 1) * ORIENTATION_CHUNK)):
            _advance_if_running(rates, field, noise, steps, state, rec, bi, line, per_step)


@kernel
def orientation_advance_serial(rates, field, noise, steps, state, rec, per_step=1):
    """:func:`orientation_advance` one swimmer after another in this thread (no threading layer)."""
    line = np.empty((4, rates.values.shape[1]))
    for bi in range(state.xy.shape[0]):
        _advance_if_running(rates, field, noise, steps, state, rec, bi, line, per_step)


@kernel
def _advance_if_running(rates, field, noise, steps, state, rec, bi, line, per_step):
    if rec.status[bi] == OK:
        st = run_range_status(field, bi, state.t[bi], state.xy[bi:bi + 1])
        if st == OK:
            _advance_swimmer(rates, field, noise, steps, state, rec, bi, line, per_step)
        else:
            rec.status[bi] = st
