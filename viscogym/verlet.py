"""The paper's integrator: inertial beads, velocity-Verlet for the conservative forces and an
exact anisotropic friction step (Strang splitting O(dt/2) B A B O(dt/2)), stable for any m/xi.

The friction step rotates each bead velocity to its (t, n) frame and multiplies by
exp(-eta xi dt / m): the conservative part stays symplectic, the dissipative part exact.
Units: L, tau; masses in xi_perp L tau.
"""
import math

import numpy as np
from numba import njit, prange

from .fields import fill_viscosity
from .forces import conservative_forces
from .recording import OK, take_sample


@njit(cache=True, inline="always")
def _decay(a):
    """exp(-a) for a >= 0; a short series where a is small (the usual case)."""
    if a < 0.02:
        return 1.0 - a * (1.0 - a * (0.5 - a * (1.0 / 6 - a * (1.0 / 24 - a * (1.0 / 120)))))
    return math.exp(-a)


@njit(cache=True, inline="always")
def _decays(eta, xi_perp, xi_par, h_over_m, dec):
    """dec[i] = (exp(-eta xi_par h/m), exp(-eta xi_perp h/m)) for a friction step of length h."""
    for i in range(eta.shape[0]):
        dec[i, 0] = _decay(eta[i] * xi_par * h_over_m)
        dec[i, 1] = _decay(eta[i] * xi_perp * h_over_m)


@njit(cache=True, inline="always")
def _friction_step(pos, vel, dec):
    """v <- d_n v + (d_t - d_n) (v.t) t with the decays ``dec``; (v.t) t = (v.T) T / |T|^2 for the
    unnormalised tangent T = r_{i+1} - r_{i-1}, so no square root is needed."""
    n = pos.shape[0]
    for i in range(n):
        lo = i - 1 if i > 0 else 0
        hi = i + 1 if i < n - 1 else n - 1
        tx = pos[hi, 0] - pos[lo, 0]
        ty = pos[hi, 1] - pos[lo, 1]
        proj = (dec[i, 0] - dec[i, 1]) * (vel[i, 0] * tx + vel[i, 1] * ty) / (tx * tx + ty * ty)
        vel[i, 0] = dec[i, 1] * vel[i, 0] + proj * tx
        vel[i, 1] = dec[i, 1] * vel[i, 1] + proj * ty


@njit(cache=True)
def _advance_swimmer(kind, p, v, bi, t, c0, fpar, ac, omega, q, b, k, kappa, xi_perp, xi_par, mass,
                     dt, n_samples, steps_per_sample, theta, out_theta, out_com, max_strain, status):
    """One swimmer's share of verlet_advance (serial: keeps parallel lowering out of the hot loop)."""
    n = p.shape[0]
    kb3 = kappa / b**3
    hm = dt / mass
    f = np.empty((n, 2))
    rot = np.empty((max(n - 2, 1), 2))
    eta = np.empty(n)
    tb = t[bi]
    conservative_forces(p, tb, c0[bi], ac, omega, q, b, k, kb3, rot, f)
    fill_viscosity(kind, fpar, p, eta)
    dec = np.empty((n, 2))
    _decays(eta, xi_perp, xi_par, 0.5 * hm, dec)
    _friction_step(p, v, dec)
    _decays(eta, xi_perp, xi_par, hm, dec)  # a uniform field keeps these for the whole call
    step = 0
    total = n_samples * steps_per_sample
    for si in range(n_samples):
        for _ in range(steps_per_sample):
            step += 1
            for i in range(n):
                v[i, 0] += 0.5 * hm * f[i, 0]
                v[i, 1] += 0.5 * hm * f[i, 1]
                p[i, 0] += dt * v[i, 0]
                p[i, 1] += dt * v[i, 1]
            conservative_forces(p, tb + step * dt, c0[bi], ac, omega, q, b, k, kb3, rot, f)
            for i in range(n):
                v[i, 0] += 0.5 * hm * f[i, 0]
                v[i, 1] += 0.5 * hm * f[i, 1]
            last = step == total
            if kind != 0 or last:
                fill_viscosity(kind, fpar, p, eta)
                _decays(eta, xi_perp, xi_par, (0.5 if last else 1.0) * hm, dec)
            _friction_step(p, v, dec)
        if not take_sample(p, b, theta, out_theta, out_com, max_strain, status, bi, si):
            break
    t[bi] = tb + step * dt


@njit(cache=True, parallel=True)
def verlet_advance(kind, pos, vel, t, c0, fpar, ac, omega, q, b, k, kappa, xi_perp, xi_par, mass,
                   dt, n_samples, steps_per_sample, theta, out_theta, out_com, max_strain, status):
    """Advance every running swimmer by n_samples * steps_per_sample steps of dt, in place.

    pos, vel (B, N, 2); t, c0, theta (B,); out_theta (B, n_samples); out_com (B, n_samples, 2);
    fpar (B, 4) per-swimmer field parameters (fields.py);
    status (B,) int: a swimmer whose status is not OK is left where it stopped. Parallel over B.
    """
    for bi in prange(pos.shape[0]):
        if status[bi] == OK:
            _advance_swimmer(kind, pos[bi], vel[bi], bi, t, c0, fpar[bi], ac, omega, q, b, k, kappa,
                             xi_perp, xi_par, mass, dt, n_samples, steps_per_sample, theta,
                             out_theta, out_com, max_strain, status)
