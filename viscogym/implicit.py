"""Implicit overdamped integrator: Xi(r) dr/dt = F(r, t), BDF2 in time, Newton-iterated.

Each step solves  (3 / (2 dt)) Xi* (r - (4 r_n - r_{n-1}) / 3) = F(r, t_{n+1})  for r = r_{n+1},
with the RFT friction Xi* evaluated at the extrapolated configuration 2 r_n - r_{n-1} (second
order). Newton's Jacobian (3 / (2 dt)) Xi* + Hess U is banded: each bead couples to two
neighbours on each side, so in the interleaved (x0, y0, x1, y1, ...) layout the half bandwidth
is 5 and a step costs O(N). The bending energy is quadratic in r (its Hessian depends on t only);
the bond Hessian is exact. BDF2 is L-stable, so the stiff bond modes are damped, not excited.
A step whose Newton iteration fails, or converges to a spurious root with a bond strained beyond
1 % (the geometric nonlinearity of stiff bonds), is retaken as backward-Euler substeps and counted.

State: ``pos`` r_n, ``vel`` (r_n - r_{n-1}) / dt and ``vel_prev`` (r_{n-1} - r_{n-2}) / dt (only
Newton's first guess uses it), so a restart with both zero starts from rest.
Units: L, tau, xi_perp L.
"""
import math

import numpy as np
from numba import njit, prange

from .drag import unit_tangent
from .fields import fill_viscosity
from .forces import conservative_forces
from .recording import NEWTON_FAILED, OK, take_sample

HALF_BAND = 5
NEWTON_MAX_ITER = 20
NEWTON_TOL = 1e-5          # Newton stops when no bead moves more than this (in b)
CHORD_BELOW = 1e-3        # increments (in b) below which the Jacobian is not refactored
CHORD_CONTRACTION = 0.25  # ... unless the last iteration shrank the increment less than this
MAX_SUBSTEPS = 64         # most backward-Euler substeps a failed step is retaken with
ACCEPT_STRAIN = 0.01      # a Newton answer with a bond strained more than this is rejected


@njit(cache=True, inline="always")
def _add_block(band, a, bb, m11, m12, m21, m22):
    """band[2a:2a+2, 2bb:2bb+2] += [[m11, m12], [m21, m22]] in (row, col - row + HALF_BAND) storage."""
    ra = 2 * a
    cb = 2 * bb
    band[ra, cb - ra + HALF_BAND] += m11
    band[ra, cb + 1 - ra + HALF_BAND] += m12
    band[ra + 1, cb - ra - 1 + HALF_BAND] += m21
    band[ra + 1, cb - ra + HALF_BAND] += m22


@njit(cache=True, inline="always")
def _add_sym(band, a, bb, m11, m12, m21, m22):
    """Add block (a, bb) and its transpose at (bb, a)."""
    _add_block(band, a, bb, m11, m12, m21, m22)
    _add_block(band, bb, a, m11, m21, m12, m22)


@njit(cache=True)
def assemble_jacobian(pos, rot, k, b, kb3, xi, c, band):
    """band = c Xi + Hess(U_bond + U_bend); xi (N, 3) holds each bead's friction (xx, xy, yy)."""
    n = pos.shape[0]
    band[:, :] = 0.0
    for r in range(2 * n, band.shape[0]):
        band[r, HALF_BAND] = 1.0
    for i in range(n):
        _add_block(band, i, i, c * xi[i, 0], c * xi[i, 1], c * xi[i, 1], c * xi[i, 2])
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
        _add_block(band, i, i, kxx, kxy, kxy, kyy)
        _add_block(band, i + 1, i + 1, kxx, kxy, kxy, kyy)
        _add_sym(band, i, i + 1, -kxx, -kxy, -kxy, -kyy)
    for j in range(n - 2):  # bending: kb3 A_j^T A_j with A_j = [Q, -(I + Q), I]
        cs = rot[j, 0]
        sn = rot[j, 1]
        _add_block(band, j, j, kb3, 0.0, 0.0, kb3)
        _add_block(band, j + 2, j + 2, kb3, 0.0, 0.0, kb3)
        d = kb3 * (2.0 + 2.0 * cs)
        _add_block(band, j + 1, j + 1, d, 0.0, 0.0, d)
        # (j, j+1): -(Q^T + I); Q = [[c, -s], [s, c]], Q^T = [[c, s], [-s, c]]
        _add_sym(band, j, j + 1, -kb3 * (cs + 1.0), -kb3 * sn, kb3 * sn, -kb3 * (cs + 1.0))
        # (j, j+2): Q^T
        _add_sym(band, j, j + 2, kb3 * cs, kb3 * sn, -kb3 * sn, kb3 * cs)
        # (j+1, j+2): -(I + Q^T)
        _add_sym(band, j + 1, j + 2, -kb3 * (1.0 + cs), -kb3 * sn, kb3 * sn, -kb3 * (1.0 + cs))


@njit(cache=True)
def band_storage(n):
    """Band matrix and right-hand side for n beads, padded with HALF_BAND identity rows so that
    every elimination loop has the fixed trip count HALF_BAND (the compiler unrolls it)."""
    m = 2 * n
    band = np.zeros((m + HALF_BAND, 2 * HALF_BAND + 1))
    rhs = np.zeros(m + HALF_BAND)
    return band, rhs


@njit(cache=True)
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


@njit(cache=True)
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


@njit(cache=True)
def friction_blocks(pos, eta, xi_perp, xi_par, xi):
    """xi[i] = (xx, xy, yy) of eta_i (xi_perp I + (xi_par - xi_perp) t t^T)."""
    for i in range(pos.shape[0]):
        tx, ty = unit_tangent(pos, i)
        d = xi_par - xi_perp
        xi[i, 0] = eta[i] * (xi_perp + d * tx * tx)
        xi[i, 1] = eta[i] * (d * tx * ty)
        xi[i, 2] = eta[i] * (xi_perp + d * ty * ty)


@njit(cache=True)
def newton_solve(kind, fpar, r, hist, xi, c, t_new, c0, ac, omega, q, b, k, kb3, tol, band, rhs, f, rot):
    """Solve c Xi (r - hist) = F(r, t_new) for r (in place, from the guess r); xi is held fixed.

    Full Newton while the increment is large, chord iterations (reusing the factors) once it is
    below CHORD_BELOW b and shrinking fast. Returns the iterations used, or -1 on failure.
    """
    n = r.shape[0]
    dmax = math.inf
    dprev = math.inf
    for it in range(NEWTON_MAX_ITER):
        conservative_forces(r, t_new, c0, ac, omega, q, b, k, kb3, rot, f)
        for i in range(n):
            ex = r[i, 0] - hist[i, 0]
            ey = r[i, 1] - hist[i, 1]
            rhs[2 * i] = f[i, 0] - c * (xi[i, 0] * ex + xi[i, 1] * ey)
            rhs[2 * i + 1] = f[i, 1] - c * (xi[i, 1] * ex + xi[i, 2] * ey)
        if dmax > CHORD_BELOW * b or dmax > CHORD_CONTRACTION * dprev:
            assemble_jacobian(r, rot, k, b, kb3, xi, c, band)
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
        if dmax < tol:
            return it + 1
    return -1


@njit(cache=True, inline="always")
def _accept(its, r, b):
    """Newton's answer is accepted only if it converged and no bond is strained beyond
    ACCEPT_STRAIN: a large step can converge to a spurious, stretched root (the geometric
    nonlinearity of stiff bonds), which must be retaken with substeps instead."""
    if its < 0:
        return False
    for i in range(r.shape[0] - 1):
        dx = r[i + 1, 0] - r[i, 0]
        dy = r[i + 1, 1] - r[i, 1]
        if abs(math.sqrt(dx * dx + dy * dy) - b) > ACCEPT_STRAIN * b:
            return False
    return True


@njit(cache=True)
def bdf2_step(kind, fpar, p, v, vprev, t_new, c0, ac, omega, q, b, k, kb3, xi_perp, xi_par, dt, tol,
              work_pos, hist, band, rhs, f, rot, eta, xi):
    """One BDF2 step of swimmer state (p = r_n, v = (r_n - r_{n-1})/dt) to t_new, in place.

    vprev = (r_{n-1} - r_{n-2})/dt gives Newton a quadratic first guess. If Newton fails, the
    step is retaken as 2, 4, ... 64 backward-Euler substeps; so is a step whose answer has a bond
    strained beyond ACCEPT_STRAIN (a spurious root). Returns (iterations, substeps), or
    iterations = -1 if even the substeps failed (p and v are then unchanged).
    """
    n = p.shape[0]
    for i in range(n):  # friction at the extrapolated configuration; history term
        for d in range(2):
            work_pos[i, d] = p[i, d] + dt * v[i, d]
            hist[i, d] = p[i, d] + dt * v[i, d] / 3.0   # (4 r_n - r_{n-1}) / 3
    fill_viscosity(kind, fpar, work_pos, eta)
    friction_blocks(work_pos, eta, xi_perp, xi_par, xi)
    for i in range(n):  # quadratic predictor 3 r_n - 3 r_{n-1} + r_{n-2}
        for d in range(2):
            work_pos[i, d] += dt * (v[i, d] - vprev[i, d])
    its = newton_solve(kind, fpar, work_pos, hist, xi, 1.5 / dt, t_new, c0, ac, omega, q, b, k, kb3,
                       tol, band, rhs, f, rot)
    if not _accept(its, work_pos, b):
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
            fill_viscosity(kind, fpar, work_pos, eta)
            friction_blocks(work_pos, eta, xi_perp, xi_par, xi)
            sub = newton_solve(kind, fpar, work_pos, hist, xi, 1.0 / h, t_new - dt + (j + 1) * h, c0,
                               ac, omega, q, b, k, kb3, tol, band, rhs, f, rot)
            if not _accept(sub, work_pos, b):
                its = -1
                break
            its += sub
        m *= 2
    if its < 0:
        return -1, subs
    for i in range(n):
        for d in range(2):
            vprev[i, d] = v[i, d]
            v[i, d] = (work_pos[i, d] - p[i, d]) / dt
            p[i, d] = work_pos[i, d]
    return its, subs


@njit(cache=True)
def _advance_swimmer(kind, p, v, vprev, bi, t, c0, fpar, ac, omega, q, b, k, kappa, xi_perp, xi_par, dt,
                     n_samples, steps_per_sample, theta, out_theta, out_com, max_strain, status, newton_iters,
                     substeps):
    """One swimmer's share of implicit_advance (serial: keeps parallel lowering out of the hot loop)."""
    n = p.shape[0]
    kb3 = kappa / b**3
    tol = NEWTON_TOL * b
    work_pos = np.empty((n, 2))
    hist = np.empty((n, 2))
    band, rhs = band_storage(n)
    f = np.empty((n, 2))
    rot = np.empty((max(n - 2, 1), 2))
    eta = np.empty(n)
    xi = np.empty((n, 3))
    tb = t[bi]
    step = 0
    for si in range(n_samples):
        for _ in range(steps_per_sample):
            its, subs = bdf2_step(kind, fpar, p, v, vprev, tb + (step + 1) * dt, c0[bi], ac, omega, q,
                                  b, k, kb3, xi_perp, xi_par, dt, tol, work_pos, hist, band, rhs, f,
                                  rot, eta, xi)
            substeps[bi] += subs
            if its < 0:
                status[bi] = NEWTON_FAILED
                break
            step += 1
            newton_iters[bi] += its
        if status[bi] != OK:
            break
        if not take_sample(p, b, theta, out_theta, out_com, max_strain, status, bi, si):
            break
    t[bi] = tb + step * dt


@njit(cache=True, parallel=True)
def implicit_advance(kind, pos, vel, vel_prev, t, c0, fpar, ac, omega, q, b, k, kappa, xi_perp, xi_par,
                     dt, n_samples, steps_per_sample, theta, out_theta, out_com, max_strain, status, newton_iters,
                     substeps):
    """Advance every running swimmer by n_samples * steps_per_sample BDF2 steps of dt, in place.

    Arrays as in verlet.verlet_advance; newton_iters (B,) accumulates the Newton iterations,
    substeps (B,) the backward-Euler substeps taken where a BDF2 step's Newton iteration failed.
    Parallel over the batch.
    """
    for bi in prange(pos.shape[0]):
        if status[bi] == OK:
            _advance_swimmer(kind, pos[bi], vel[bi], vel_prev[bi], bi, t, c0, fpar[bi], ac, omega, q, b, k, kappa,
                             xi_perp, xi_par, dt, n_samples, steps_per_sample, theta, out_theta,
                             out_com, max_strain, status, newton_iters, substeps)
