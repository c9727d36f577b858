"""Conservative forces of the bead chain against independent references: the energy of
docs/model.md written out in numpy and its finite-difference gradient, the bond rotations of the
curvature wave, the exact equilibrium of a spontaneously curved arc, and the relaxation rate of the
lowest bending mode of a passive rod against the discrete beam written out in numpy and against the
free-free Euler-Bernoulli beam (beta L = 4.7300)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from tests.physics.reference import (FREE_FREE_BETA_L, TWO_PI, energy_reference, lowest_bending_mode,
                                     make_chain, random_bent_chain)
from viscogym.physics.forces import bend_rotations, conservative_forces
from viscogym.simulation.scene import load_scene
from viscogym.simulation.swimmers import Swimmers

FORCE_CASES = {
    # name: (n, c0, ac, t, which terms): "both" uses the paper's k and kappa
    "paper-both": (50, -0.8, 6.28, 0.37, "both"),
    "paper-bend-only": (50, 1.3, 6.28, 0.81, "bend"),
    "paper-bond-only": (50, 0.5, 6.28, 0.12, "bond"),
    "large-angles": (8, 2.0, 20.0, 0.63, "both"),      # b C up to ~3 rad: the libm branch of the rotation
}


def _chain_for(case):
    n, c0, ac, t, terms = FORCE_CASES[case]
    chain = make_chain(n, ac=ac)
    if terms == "bend":
        chain = chain._replace(k=0.0)
    elif terms == "bond":
        chain = chain._replace(kappa=0.0, kb3=0.0)
    return chain, c0, t


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("case", sorted(FORCE_CASES))
def test_forces_are_minus_energy_gradient(case, seed):
    chain, c0, t = _chain_for(case)
    n, b = chain.n, chain.b
    rng = np.random.default_rng(seed)
    pos = random_bent_chain(rng, n, b)
    f = np.empty_like(pos)
    rot = np.empty((n - 2, 2))
    u = conservative_forces(chain, pos, t, c0, rot, f)

    def energy(p):
        return energy_reference(p, t, c0, chain.ac, chain.omega, chain.q, b, chain.k, chain.kappa)

    u_ref = energy(pos)
    assert u_ref > 0
    assert u == pytest.approx(u_ref, rel=1e-10)      # the same sums in another order: round-off only
    h = 1e-6 * b
    grad = np.empty_like(pos)
    for i in range(n):
        for d in range(2):
            p_plus, p_minus = pos.copy(), pos.copy()
            p_plus[i, d] += h
            p_minus[i, d] -= h
            grad[i, d] = (energy(p_plus) - energy(p_minus)) / (2 * h)
    # central differences at h = 1e-6 b: truncation O(h^2) ~ 1e-12, round-off ~ 1e-16 U / h ~ 1e-8
    err = np.linalg.norm(f + grad) / np.linalg.norm(grad)
    assert err < 1e-6, f"|f + grad U| / |grad U| = {err:.3g}"


@pytest.mark.parametrize("n, c0, ac, t", [(50, 0.0, 6.28, 0.0), (50, -0.8, 6.28, 0.37),
                                          (8, 2.0, 20.0, 0.63), (30, 0.3, 0.0, 0.9)])
def test_bend_rotations_follow_the_travelling_wave(n, c0, ac, t):
    """rot[j] = (cos, sin)(b C(s_{j+1}, t)), C = C0 + Ac sin(q s - omega t), s_j = j b: both the
    Taylor branch (|b C| < 0.4) and the libm branch, and the recurrence over j, to round-off."""
    chain = make_chain(n, ac=ac)
    rot = np.empty((n - 2, 2))
    bend_rotations(chain, t, c0, rot)
    s = chain.b * np.arange(1, n - 1)
    ang = chain.b * (c0 + ac * np.sin(chain.q * s - chain.omega * t))
    np.testing.assert_allclose(rot[:, 0], np.cos(ang), rtol=0, atol=1e-13)
    np.testing.assert_allclose(rot[:, 1], np.sin(ang), rtol=0, atol=1e-13)


@pytest.mark.parametrize("c0", [0.7, -2.5])
def test_arc_of_the_spontaneous_curvature_is_force_free(c0):
    """Ac = 0: an arc whose bond direction turns anticlockwise by b C0 per bond (Rot(phi) rotates
    anticlockwise, docs/model.md) at rest length is an exact equilibrium; the mirror arc is not."""
    n = 20
    chain = make_chain(n, ac=0.0)
    b = chain.b

    def arc(turn):
        ang = 0.3 + turn * np.arange(n - 1)
        steps = b * np.stack([np.cos(ang), np.sin(ang)], axis=1)
        return np.vstack([np.zeros(2), np.cumsum(steps, axis=0)])

    f = np.empty((n, 2))
    rot = np.empty((n - 2, 2))
    u = conservative_forces(chain, arc(b * c0), 0.4, c0, rot, f)
    scale = chain.kb3 * b * abs(b * c0)                 # the bending force of one bond turned by b C0
    assert u < 1e-24 and np.abs(f).max() < 1e-10 * scale
    conservative_forces(chain, arc(-b * c0), 0.4, c0, rot, f)
    assert np.abs(f).max() > 0.1 * scale


# ------------------------------------------------------- relaxation of the lowest bending mode
RELAX_STEPS = {20: 4096, 100: 2048, 199: 2048}
"""Steps per beat of the relaxation runs. The mode decays at lambda ~ 26 .. 31 / tau; BDF2 makes an
error of about (lambda dt)^2 / 3 in the rate: 2e-5 at 4096 steps per beat, 8e-5 at 2048."""


def relaxation_rate(n: int, integrator: str = "implicit", theta: float = 0.7, amplitude: float = 1e-2):
    """Decay rate (1/tau) of the lowest bending mode of a passive straight rod (Ac = C0 = 0, uniform
    field, Sp^4 = 100) simulated by ``integrator``, started at rest with a transverse displacement of
    ``amplitude`` L along the mode; and the chain that ran it.

    The displacement is projected on the mode shape v, a(t) = v . h(t); log a is fitted over
    t = 0.05 .. 0.3 tau, after the start-up transient (BDF2 from rest; verlet's fast inertial root
    ~ xi/m = 1000 / tau), before a(t) nears round-off.
    """
    over = {"flagellum.beads": n, "flagellum.amplitude": 0.0, "flagellum.c0": 0.0, "flagellum.sp4": 100.0,
            "field.kind": "uniform", "field.alpha": 0.0, "integrator.kind": integrator,
            "integrator.steps_per_beat": RELAX_STEPS.get(n) if integrator == "implicit" else None,
            "initial.theta": theta, "initial.x": 0.3, "initial.y": -0.2}
    sw = Swimmers(load_scene("paper-symmetric", over))
    _, v = lowest_bending_mode(n)
    normal = np.array([-math.sin(theta), math.cos(theta)])
    rest = sw.pos[0].copy()
    sw.pos[0] += amplitude * (v / np.abs(v).max())[:, None] * normal
    shapes = sw.shapes(64)[:, 0]                                   # (64, N, 2) over one beat
    a = ((shapes - rest) @ normal) @ v
    t = np.arange(64) / 64.0
    fit = (t >= 0.05) & (t <= 0.3)
    assert np.all(a[fit] > 0)
    return -np.polyfit(t[fit], np.log(a[fit]), 1)[0], sw.chain


def test_bending_mode_relaxes_at_the_discrete_beam_rate():
    """Linearised about a straight rod the transverse displacement obeys
    xi_perp b dh/dt = -(kappa / b^3) D^T D h (bending term of docs/model.md, friction xi_perp b on
    every bead), so the lowest mode decays at kappa mu / (xi_perp b^4) with kappa = 2 pi / Sp^4.

    Tolerance 5e-4: BDF2 at 4096 steps per beat adds 2e-5, the amplitude's geometric nonlinearity
    O((h / L)^2) ~ 1e-4; a 1 % error in the bending force or in kappa fails it by 20x."""
    n = 20
    rate, _ = relaxation_rate(n)
    mu, _ = lowest_bending_mode(n)
    b = 1.0 / (n - 1)
    kappa = TWO_PI / 100.0
    want = kappa * mu / (1.0 * b**4)
    assert rate == pytest.approx(want, rel=5e-4)


@pytest.mark.slow
def test_bending_mode_converges_to_the_free_free_beam():
    """The continuum limit: a free-free Euler-Bernoulli beam relaxes at kappa (beta L)^4 / (xi_perp L^4),
    beta L = 4.7300. The discrete rate converges as b (the end beads carry the full friction b xi):
    Richardson from b = 1/99 and 1/198 leaves -0.05 % (the same extrapolation of the numpy eigenvalues),
    BDF2 at 2048 steps per beat +8e-5; tolerance 0.2 %."""
    kappa = TWO_PI / 100.0
    r100, _ = relaxation_rate(100)
    r199, _ = relaxation_rate(199)
    extrapolated = 2.0 * r199 - r100
    assert extrapolated == pytest.approx(kappa * FREE_FREE_BETA_L**4, rel=2e-3)
    # the discrete reference converges to the same constant (it is the continuum beam)
    discrete = [lowest_bending_mode(n)[0] * (n - 1) ** 4 for n in (100, 199)]
    assert 2 * discrete[1] - discrete[0] == pytest.approx(FREE_FREE_BETA_L**4, rel=1e-3)
