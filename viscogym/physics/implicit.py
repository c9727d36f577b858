"""Implicit overdamped integrator: Xi(r) dr/dt = F(r, t), BDF2 or BDF3 in time, Newton-iterated.

BDF2 (the default) solves  (3 / (2 dt)) Xi* (r - (4 r_n - r_{n-1}) / 3) = F(r, t_{n+1})  for
r = r_{n+1}, with the RFT friction Xi* at the extrapolated configuration 2 r_n - r_{n-1} (second
order). BDF3 solves  (11 / (6 dt)) Xi* (r - (18 r_n - 9 r_{n-1} + 2 r_{n-2}) / 11) = F(r, t_{n+1})
with Xi* at the quadratic extrapolation 3 r_n - 3 r_{n-1} + r_{n-2} (third order). Newton's
Jacobian c Xi* + Hess U is banded: each bead couples to two neighbours on each side, so in the
interleaved (x0, y0, x1, y1, ...) layout the half bandwidth is 5 and a step costs O(N). The
bending energy is quadratic in r (its Hessian depends on t only); the bond Hessian is exact. BDF2
is L-stable and BDF3 stiffly stable (A(86 deg), damping at infinity), so the stiff bond modes,
whose eigenvalues are real and negative, are damped, not excited. A step whose Newton iteration
fails, or converges to a spurious root (a bond strained beyond 1 %, or turned by more than a right
angle: the geometric nonlinearity of stiff bonds), is retaken as backward-Euler substeps and
counted.

State (:class:`~viscogym.physics.params.State`): ``pos`` r_n, ``vel`` (r_n - r_{n-1}) / dt and
``vel_prev`` (r_{n-1} - r_{n-2}) / dt (BDF2's first guess, BDF3's history), ``vel_prev2``
(r_{n-2} - r_{n-3}) / dt and ``vel_prev3`` (r_{n-3} - r_{n-4}) / dt (BDF3's first guess), so a
restart with all four zero starts from rest.
Units: L, tau, xi_perp L.
"""
import math
from typing import NamedTuple

import numpy as np
from numba import prange

from viscogym.physics.banded import (
    HALF_BAND,
    add_diagonal,
    add_sym,
    band_factor,
    band_lu_solve,
    band_storage,
)
from viscogym.physics.fields import fill_viscosity
from viscogym.physics.forces import bend_rotations, conservative_forces, forces_with_rotations
from viscogym.physics.friction import friction_blocks
from viscogym.physics.jit import kernel
from viscogym.physics.noise import rotational_kick
from viscogym.physics.sampling import NEWTON_FAILED, OK, may_advance, take_sample

NEWTON_MAX_ITER = 20
NEWTON_TOL = 1e-5          # Newton stops when no bead moves more than this (in b)
CHORD_BELOW = 1e-3        # increments (in b) below which the Jacobian is not refactored
CHORD_CONTRACTION = 0.25  # ... unless the last iteration shrank the increment less than this
MAX_SUBSTEPS = 64         # most backward-Euler substeps a failed step is retaken with
ACCEPT_STRAIN = 0.01      # a Newton answer with a bond strained more than this is rejected


class Work(NamedTuple):
    """Scratch arrays of one swimmer's steps (N beads)."""
    pos: np.ndarray    # (N, 2) Newton's iterate r
    hist: np.ndarray   # (N, 2) the history term of the step
    band: np.ndarray   # banded Newton matrix (banded.band_storage)
    rhs: np.ndarray    # its right-hand side, then the increment
    f: np.ndarray      # (N, 2) conservative forces
    rot: np.ndarray    # (N - 2, 2) bond rotations of the bending energy
    eta: np.ndarray    # (N,) eta / eta0 at the beads
    xi: np.ndarray     # (N, 3) friction tensors (xx, xy, yy)


@kernel
def new_work(n):
    band, rhs = band_storage(n)
    return Work(np.empty((n, 2)), np.empty((n, 2)), band, rhs, np.empty((n, 2)), np.empty((max(n - 2, 1), 2)),
                np.empty(n), np.empty((n, 3)))


@kernel
def assemble_jacobian(chain, pos, rot, xi, c, band, lower):
    """band = c Xi + Hess(U_bond + U_bend); xi (N, 3) holds each bead's friction (xx, xy, yy),
    rot the bond rotations of the bending energy at this time. The upper band, all that
    band_factor reads, and, if ``lower``, the lower band too (today's kernel's work, kept for the
    benchmark's comparison, and for a dense copy); the upper band is the same to the bit."""
    n = pos.shape[0]
    k = chain.k
    b = chain.b
    kb3 = chain.kb3
    band[:, :] = 0.0
    for r in range(2 * n, band.shape[0]):
        band[r, HALF_BAND] = 1.0
    for i in range(n):
        add_diagonal(band, i, c * xi[i, 0], c * xi[i, 1], c * xi[i, 2], lower)
    for i in range(n - 1):  # bonds: K = k [u u^T + (1 - b/l)(I - u u^T)]
        dx = pos[i + 1, 0] - pos[i, 0]
        dy = pos[i + 1, 1] - pos[i, 1]
        ln = math.sqrt(dx * dx + dy * dy)
        ux = dx / ln
        uy = dy / ln
        s = 1.0 - b / ln
        kxx = k * (ux * ux + s * (1.0 - ux * ux))
        kxy = k * (ux * uy * (1.0 - s))
        kyy = k * (uy * uy + s * (1.0 - uy * uy))
        add_diagonal(band, i, kxx, kxy, kyy, lower)
        add_diagonal(band, i + 1, kxx, kxy, kyy, lower)
        add_sym(band, i, i + 1, -kxx, -kxy, -kxy, -kyy, lower)
    for j in range(n - 2):  # bending: kb3 A_j^T A_j with A_j = [Q, -(I + Q), I]
        cs = rot[j, 0]
        sn = rot[j, 1]
        add_diagonal(band, j, kb3, 0.0, kb3, lower)
        add_diagonal(band, j + 2, kb3, 0.0, kb3, lower)
        d = kb3 * (2.0 + 2.0 * cs)
        add_diagonal(band, j + 1, d, 0.0, d, lower)
        # (j, j+1): -(Q^T + I); Q = [[c, -s], [s, c]], Q^T = [[c, s], [-s, c]]
        add_sym(band, j, j + 1, -kb3 * (cs + 1.0), -kb3 * sn, kb3 * sn, -kb3 * (cs + 1.0), lower)
        # (j, j+2): Q^T
        add_sym(band, j, j + 2, kb3 * cs, kb3 * sn, -kb3 * sn, kb3 * cs, lower)
        # (j+1, j+2): -(I + Q^T)
        add_sym(band, j + 1, j + 2, -kb3 * (1.0 + cs), -kb3 * sn, kb3 * sn, -kb3 * (1.0 + cs), lower)


@kernel(inline="always")
def newton_converged(it, dmax, dprev, tol, on_estimate):
    """Whether Newton stops after iteration ``it`` (from 0) with increments dmax, dprev (the one
    before; in b): when dmax < tol, or, ``on_estimate``, when the remaining error estimated from the
    contraction theta = dmax / dprev of the last two increments, theta / (1 - theta) dmax, is below
    tol (Hairer and Wanner's test; it needs two iterations and theta < 1)."""
    if not on_estimate:
        return dmax < tol
    theta = dmax / dprev
    return it > 0 and theta < 1.0 and theta / (1.0 - theta) * dmax < tol


@kernel
def newton_solve(chain, w, c, t_new, c0, tol, on_estimate, reference):
    """Solve c Xi (r - w.hist) = F(r, t_new) for r = w.pos (in place, from the guess in w.pos);
    the friction w.xi is held fixed.

    Full Newton while the increment is large, chord iterations (reusing the factors) once it is
    below CHORD_BELOW b and shrinking fast; stops by :func:`newton_converged` (``on_estimate``:
    BDF3's test). w.rot holds the bond rotations at t_new (forces.bend_rotations). ``reference``:
    today's kernel's work, kept for the benchmark's comparison, to the same results: the rotations
    computed anew (into w.rot) at every iteration, the Jacobian's lower band assembled too.
    Returns the iterations used, or -1 on failure.
    """
    r, hist, xi, band, rhs, f, rot = w.pos, w.hist, w.xi, w.band, w.rhs, w.f, w.rot
    n = r.shape[0]
    dmax = math.inf
    dprev = math.inf
    for it in range(NEWTON_MAX_ITER):
        if reference:
            conservative_forces(chain, r, t_new, c0, rot, f)
        else:
            forces_with_rotations(chain, r, rot, f)
        for i in range(n):
            ex = r[i, 0] - hist[i, 0]
            ey = r[i, 1] - hist[i, 1]
            rhs[2 * i] = f[i, 0] - c * (xi[i, 0] * ex + xi[i, 1] * ey)
            rhs[2 * i + 1] = f[i, 1] - c * (xi[i, 1] * ex + xi[i, 2] * ey)
        if dmax > CHORD_BELOW * chain.b or dmax > CHORD_CONTRACTION * dprev:
            assemble_jacobian(chain, r, rot, xi, c, band, reference)
            if not band_factor(band, 2 * n):
                return -1
        band_lu_solve(band, rhs, 2 * n)
        for m in range(2 * n, rhs.shape[0]):
            rhs[m] = 0.0
        dprev = dmax
        dmax = 0.0
        for i in range(n):
            r[i, 0] += rhs[2 * i]
            r[i, 1] += rhs[2 * i + 1]
            dmax = max(dmax, abs(rhs[2 * i]), abs(rhs[2 * i + 1]))
        if not math.isfinite(dmax):
            return -1
        if newton_converged(it, dmax, dprev, tol, on_estimate):
            return it + 1
    return -1


@kernel(inline="always")
def bdf_coefficient(order, dt):
    """c of the BDF step  c Xi* (r - history) = F(r): 3 / (2 dt) for BDF2, 11 / (6 dt) for BDF3."""
    return 11.0 / (6.0 * dt) if order == 3 else 1.5 / dt


@kernel(inline="always")
def _accept(its, r, r_old, b, first):
    """Newton's answer r (from the step's start r_old) is accepted only if it converged, no bond is
    strained beyond ACCEPT_STRAIN and, unless this is the ``first`` step after a reset (where the
    straight rod takes the beat's shape), no bond turned by more than a right angle. A large step
    can converge to a spurious root, stretched or folded over (the geometric nonlinearity of stiff
    bonds), which must be retaken with substeps instead."""
    if its < 0:
        return False
    for i in range(r.shape[0] - 1):
        dx = r[i + 1, 0] - r[i, 0]
        dy = r[i + 1, 1] - r[i, 1]
        if abs(math.sqrt(dx * dx + dy * dy) - b) > ACCEPT_STRAIN * b:
            return False
        if not first and dx * (r_old[i + 1, 0] - r_old[i, 0]) + dy * (r_old[i + 1, 1] - r_old[i, 1]) < 0.0:
            return False
    return True


@kernel
def substep_fallback(chain, kind, fp, grid, p, t_new, c0, dt, tol, w, first):
    """The fallback of :func:`bdf_step` for a step to t_new whose Newton answer was not accepted:
    retaken from r_n = p as 2, 4, ... MAX_SUBSTEPS backward-Euler substeps, until one count
    succeeds. Returns (iterations, substeps), iterations = -1 if every count failed; the answer is
    left in w.pos; ``first``: as bdf_step's. (Shared by the per-swimmer and the batched kernel, which
    calls it per lane.)"""
    n = p.shape[0]
    b = chain.b
    work_pos, hist, eta, xi = w.pos, w.hist, w.eta, w.xi
    its = -1
    subs = 0
    m = 2
    while its < 0 and m <= MAX_SUBSTEPS:   # fall back on backward-Euler substeps from r_n
        its = 0
        subs = m
        for i in range(n):
            for d in range(2):
                work_pos[i, d] = p[i, d]
        h = dt / m
        for j in range(m):
            for i in range(n):
                for d in range(2):
                    hist[i, d] = work_pos[i, d]
            t_sub = t_new - dt + (j + 1) * h
            fill_viscosity(kind, fp, grid, t_sub, work_pos, eta)
            friction_blocks(chain, work_pos, eta, xi)
            bend_rotations(chain, t_sub, c0, w.rot)
            sub = newton_solve(chain, w, 1.0 / h, t_sub, c0, tol, False, False)
            if not _accept(sub, work_pos, hist, b, first):
                its = -1
                break
            its += sub
        m *= 2
    return its, subs


@kernel
def bdf_step(chain, kind, fp, grid, p, v, vprev, vprev2, vprev3, t_new, c0, dt, order, tol, w, reference, first):
    """One BDF step of ``order`` 2 or 3 of one swimmer (p = r_n, v = (r_n - r_{n-1})/dt,
    vprev = (r_{n-1} - r_{n-2})/dt, vprev2 = (r_{n-2} - r_{n-3})/dt, vprev3 = (r_{n-3} - r_{n-4})/dt,
    field ``kind`` with parameters ``fp`` and grid ``grid``) to t_new, in place; ``w`` is its
    :class:`Work` scratch; ``reference``: today's kernel's work (:func:`newton_solve`'s); ``first``:
    the step from the straight rod at rest (its bonds may turn by more than a right angle: :func:`_accept`).

    Newton starts from an extrapolation of higher order than the formula's: BDF2 from the
    quadratic 3 r_n - 3 r_{n-1} + r_{n-2}, BDF3 from the quartic
    5 r_n - 10 r_{n-1} + 10 r_{n-2} - 5 r_{n-3} + r_{n-4} (the friction is at the extrapolation of
    the formula's own order). If Newton fails, the step is retaken as 2, 4, ... 64 backward-Euler
    substeps; so is a step whose answer is a spurious root (:func:`_accept`). Returns (iterations,
    substeps), or iterations = -1 if even the substeps failed (p and the velocities are then
    unchanged).
    """
    n = p.shape[0]
    b = chain.b
    work_pos, hist, eta, xi = w.pos, w.hist, w.eta, w.xi
    for i in range(n):  # friction at the extrapolated configuration; history term
        for d in range(2):
            if order == 3:   # quadratic extrapolation
                work_pos[i, d] = p[i, d] + dt * (2.0 * v[i, d] - vprev[i, d])
                hist[i, d] = p[i, d] + dt * (7.0 * v[i, d] - 2.0 * vprev[i, d]) / 11.0
            else:            # linear extrapolation
                work_pos[i, d] = p[i, d] + dt * v[i, d]
                hist[i, d] = p[i, d] + dt * v[i, d] / 3.0   # (4 r_n - r_{n-1}) / 3
    fill_viscosity(kind, fp, grid, t_new, work_pos, eta)
    friction_blocks(chain, work_pos, eta, xi)
    if order == 3:
        for i in range(n):  # quartic predictor r_n + dt (4 v - 6 vprev + 4 vprev2 - vprev3)
            for d in range(2):
                work_pos[i, d] = p[i, d] + dt * (4.0 * v[i, d] - 6.0 * vprev[i, d] + 4.0 * vprev2[i, d]
                                                 - vprev3[i, d])
    else:
        for i in range(n):  # quadratic predictor 3 r_n - 3 r_{n-1} + r_{n-2}
            for d in range(2):
                work_pos[i, d] += dt * (v[i, d] - vprev[i, d])
    if not reference:
        bend_rotations(chain, t_new, c0, w.rot)
    its = newton_solve(chain, w, bdf_coefficient(order, dt), t_new, c0, tol, order == 3, reference)
    subs = 0
    if not _accept(its, work_pos, p, b, first):
        its, subs = substep_fallback(chain, kind, fp, grid, p, t_new, c0, dt, tol, w, first)
    if its < 0:
        return -1, subs
    for i in range(n):
        for d in range(2):
            vprev3[i, d] = vprev2[i, d]
            vprev2[i, d] = vprev[i, d]
            vprev[i, d] = v[i, d]
            v[i, d] = (work_pos[i, d] - p[i, d]) / dt
            p[i, d] = work_pos[i, d]
    return its, subs


START_STEPS = 2
"""Steps after a reset taken as START_SUBSTEPS finer BDF2 steps each (:func:`start_step`); a reset
sets a swimmer's ``State.start`` to it, each start step counts it down."""
START_SUBSTEPS = 8


@kernel
def start_step(chain, kind, fp, grid, p, v, vprev, vprev2, vprev3, t_new, c0, dt, tol, w, reference, left):
    """One of the START_STEPS steps after a reset (``left`` of them still to take, this one
    included), to t_new, as START_SUBSTEPS BDF2 steps of dt / START_SUBSTEPS (each as
    :func:`bdf_step` takes it, fallback included); same contract as bdf_step.

    Why: the beat switches on at t = 0 on a rod at rest, so r(t) has a kink there. A multistep
    formula whose history reaches across it is first-order accurate (the start turn at 64 steps
    per beat was 0.9 degree off), while one whose history lies at t >= 0 keeps its order, r(t)
    being smooth on that side. The fine steps resolve the kink to their own step; after two
    steps BDF3's history r_0, r_1, r_2 lies on the smooth side. Between the two steps the fine
    history (zero at a reset: the rod at rest before t = 0) lives in vprev2 and vprev3, which
    the coarse formula reads only from its third step on (its predictor; they hold zeros,
    the rest before t = 0, after the second)."""
    n = p.shape[0]
    h = dt / START_SUBSTEPS
    first = left == START_STEPS
    x = p.copy()
    vf = vprev2.copy()
    vpf = vprev3.copy()
    spare = np.zeros((n, 2))
    spare2 = np.zeros((n, 2))
    its = 0
    subs = 0
    for j in range(START_SUBSTEPS):
        fi, fs = bdf_step(chain, kind, fp, grid, x, vf, vpf, spare, spare2, t_new - dt + (j + 1) * h, c0, h, 2, tol,
                          w, reference, first and j == 0)
        subs += fs
        if fi < 0:
            return -1, subs
        its += fi
    last = left == 1          # the fine history is not needed again
    for i in range(n):
        for d in range(2):
            vprev3[i, d] = 0.0 if last else vpf[i, d]
            vprev2[i, d] = 0.0 if last else vf[i, d]
            vprev[i, d] = v[i, d]
            v[i, d] = (x[i, d] - p[i, d]) / dt
            p[i, d] = x[i, d]
    return its, subs


@kernel
def _advance_swimmer(chain, field, noise, steps, state, rec, bi, reference):
    """Swimmer bi's share of :func:`implicit_advance` (serial: keeps parallel lowering out of the
    hot loop); ``reference``: as bdf_step's."""
    n = chain.n
    dt = steps.dt
    tol = NEWTON_TOL * chain.b
    kind = field.kind
    fp = field.params[bi]
    grid = field.grids[fp.grid]
    p = state.pos[bi]
    v = state.vel[bi]
    vprev = state.vel_prev[bi]
    vprev2 = state.vel_prev2[bi]
    vprev3 = state.vel_prev3[bi]
    c0 = state.c0[bi]
    w = new_work(n)
    k0 = round(state.t[bi] / dt)   # steps since reset: times are whole steps, however a run is split
    step = 0
    for si in range(steps.n_samples):
        for _ in range(steps.steps_per_sample):
            t_new = (k0 + step + 1) * dt
            left = state.start[bi]
            if left > 0:
                its, subs = start_step(chain, kind, fp, grid, p, v, vprev, vprev2, vprev3, t_new, c0, dt, tol, w,
                                       reference, left)
            else:
                its, subs = bdf_step(chain, kind, fp, grid, p, v, vprev, vprev2, vprev3, t_new, c0, dt, steps.order,
                                     tol, w, reference, False)
            rec.substeps[bi] += subs
            if its < 0:
                rec.status[bi] = NEWTON_FAILED
                break
            step += 1
            if left > 0:
                state.start[bi] = left - 1
            rec.newton_iters[bi] += its
            rotational_kick(noise, state.rng, bi, dt, p, (v, vprev, vprev2, vprev3))
        if rec.status[bi] != OK:
            break
        if not take_sample(chain, field, p, (k0 + step) * dt, state, rec, bi, si):
            break
    state.t[bi] = (k0 + step) * dt


@kernel(parallel=True)
def implicit_advance(chain, field, noise, steps, state, rec):
    """Advance every swimmer whose ``rec.status`` is OK by steps.n_samples * steps.steps_per_sample
    BDF steps (of steps.order) of steps.dt, in place, recording a sample after every
    steps_per_sample steps.
    ``rec.newton_iters`` accumulates the Newton iterations, ``rec.substeps`` the backward-Euler
    substeps of failed steps. Parallel over the batch, each swimmer integrated serially, doing
    today's kernel's work (the benchmark's reference; the batched kernel runs a chunk of one or two
    swimmers with this code, less the repeated bond rotations, to the same results)."""
    for bi in prange(state.pos.shape[0]):
        if may_advance(field, state, rec, bi):
            _advance_swimmer(chain, field, noise, steps, state, rec, bi, True)


@kernel
def implicit_advance_serial(chain, field, noise, steps, state, rec):
    """:func:`implicit_advance` one swimmer after another in this thread: no threading layer is started
    (the kernel for one swimmer, and for processes forked after the parent started OpenMP)."""
    for bi in range(state.pos.shape[0]):
        if may_advance(field, state, rec, bi):
            _advance_swimmer(chain, field, noise, steps, state, rec, bi, True)
