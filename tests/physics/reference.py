"""Independent references for the physics tests, written out from docs/model.md and
docs/conventions.md in plain numpy: nothing here calls the code under test.

Units: L = 1, tau = 1, xi_perp = 1 per length at eta0 (per bead: xi_perp b).
"""
from __future__ import annotations

import math

import numpy as np

from viscogym.physics.params import Chain

TWO_PI = 2.0 * math.pi
FRICTION_RATIO = 1.81             # xi_perp / xi_par (conventions.md default)
STIFFNESS = 3.18e-4               # kappa / L = 3.18e-4 k b^2
MASS = 1e-3                       # m / (xi_perp b), tau
FREE_FREE_BETA_L = 4.730040744862704
"""First root of cos(x) cosh(x) = 1: the lowest bending mode of a free-free Euler-Bernoulli beam,
decay rate kappa beta^4 / xi_perp in a viscous fluid (any beam-vibration table)."""


def paper_constants(n: int, sp4: float = 100.0):
    """(b, omega, q, k, kappa) of the conventions.md defaults for n beads: tau = 1, lambda = L,
    kappa = L^4 xi_perp omega / Sp^4, k from kappa / L = 3.18e-4 k b^2."""
    b = 1.0 / (n - 1)
    omega = TWO_PI
    kappa = omega / sp4
    return b, omega, TWO_PI, kappa / (STIFFNESS * b * b), kappa


def make_chain(n: int, ac: float = 6.28, sp4: float = 100.0, k: float | None = None,
               kappa: float | None = None, ratio: float = FRICTION_RATIO, mass: float = MASS) -> Chain:
    """A Chain built by hand from the conventions (not by simulation.model)."""
    b, omega, q, k0, kappa0 = paper_constants(n, sp4)
    k = k0 if k is None else k
    kappa = kappa0 if kappa is None else kappa
    return Chain(n=n, b=b, omega=omega, q=q, ac=ac, k=k, kappa=kappa, kb3=kappa / b**3,
                 xi_perp=b, xi_par=b / ratio, mass=mass * b)


def energy_reference(pos, t, c0, ac, omega, q, b, k, kappa):
    """U_bond + U_bend of docs/model.md.

    U_bond = k/2 sum (|R_i| - b)^2; U_bend = kappa/(2 b^3) sum_i |R_{i+1} - Rot(b C(s_{i+1}, t)) R_i|^2,
    R_i = r_{i+1} - r_i, C(s, t) = C0 + Ac sin(q s - omega t), s_j = j b.
    """
    r = np.diff(pos, axis=0)
    u_bond = 0.5 * k * np.sum((np.linalg.norm(r, axis=1) - b) ** 2)
    s = b * np.arange(1, pos.shape[0] - 1)
    ang = b * (c0 + ac * np.sin(q * s - omega * t))
    c, sn = np.cos(ang), np.sin(ang)
    rot_r = np.stack([c * r[:-1, 0] - sn * r[:-1, 1], sn * r[:-1, 0] + c * r[:-1, 1]], axis=1)
    u_bend = 0.5 * kappa / b**3 * np.sum((r[1:] - rot_r) ** 2)
    return u_bond + u_bend


def random_bent_chain(rng, n, b, bend=0.6, stretch=0.05):
    """A chain with random bond angles (up to +-bend) and bond lengths b (1 +- stretch)."""
    angles = np.cumsum(rng.uniform(-bend, bend, n - 1)) + rng.uniform(0, TWO_PI)
    lengths = b * (1.0 + rng.uniform(-stretch, stretch, n - 1))
    steps = lengths[:, None] * np.stack([np.cos(angles), np.sin(angles)], axis=1)
    return np.vstack([np.zeros(2), np.cumsum(steps, axis=0)]) + rng.normal(size=2)


def rod(n, b, theta, x=0.0, y=0.0):
    """A straight chain of n beads, bond b, polarity P = r_0 - r_{N-1} at angle theta, centre (x, y)."""
    offs = ((n - 1) / 2.0 - np.arange(n)) * b
    return np.stack([x + offs * math.cos(theta), y + offs * math.sin(theta)], axis=-1)


def tangents(pos):
    """Unit tangents along r_{i+1} - r_{i-1}, one-sided at the two ends (docs/model.md)."""
    n = pos.shape[0]
    lo = np.maximum(np.arange(n) - 1, 0)
    hi = np.minimum(np.arange(n) + 1, n - 1)
    t = pos[hi] - pos[lo]
    return t / np.linalg.norm(t, axis=1, keepdims=True)


def rft_tensors(pos, eta, xi_perp, xi_par):
    """(N, 2, 2) per-bead RFT friction eta_i (xi_perp n n^T + xi_par t t^T)."""
    t = tangents(pos)
    nrm = np.stack([-t[:, 1], t[:, 0]], axis=1)
    return eta[:, None, None] * (xi_perp * nrm[:, :, None] * nrm[:, None, :]
                                 + xi_par * t[:, :, None] * t[:, None, :])


def second_difference(n):
    """(N - 2, N) matrix of h_{j+2} - 2 h_{j+1} + h_j: the straight-rod linearisation of the
    bending term R_{j+1} - R_j (C = 0) of docs/model.md."""
    d = np.zeros((n - 2, n))
    for j in range(n - 2):
        d[j, j:j + 3] = (1.0, -2.0, 1.0)
    return d


def lowest_bending_mode(n):
    """(mu, v): the lowest non-rigid eigenpair of D^T D (D the second difference). A passive straight
    chain (Ac = C0 = 0, uniform field) relaxes a transverse displacement h along v as
    xi_perp b dh/dt = -(kappa / b^3) mu h; the two zero modes are the rigid translation and rotation."""
    d = second_difference(n)
    mu, vecs = np.linalg.eigh(d.T @ d)
    assert abs(mu[0]) < 1e-10 and abs(mu[1]) < 1e-10 and mu[2] > 1e-8
    return float(mu[2]), vecs[:, 2]


def wrap(a):
    """Angle difference wrapped to (-pi, pi]."""
    return np.angle(np.exp(1j * np.asarray(a)))
