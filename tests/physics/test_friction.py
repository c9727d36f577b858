"""Resistive-force drag against the RFT law of docs/model.md written out in the test:
f_i = -eta_i (xi_perp n n^T + xi_par t t^T) v_i, t_i along r_{i+1} - r_{i-1} (one-sided at the
ends), in its three forms (drag forces, the implicit integrator's friction tensors, the verlet
integrator's exact friction step and its decays), the exact rotational drag of a rigid rod, and a
straight rod coasting along and across its axis."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import expm

from tests.physics.reference import FRICTION_RATIO, TWO_PI, make_chain, random_bent_chain, rft_tensors, rod, tangents
from viscogym.analysis import fits
from viscogym.analysis import theory
from viscogym.physics.friction import drag_forces, exact_friction_step, friction_blocks, friction_decays
from viscogym.simulation.scene import load_scene
from viscogym.simulation.swimmers import Swimmers


def _bent(seed=7, n=9, bend=0.9):
    """A bent, slightly stretched chain, a non-uniform eta and the chain parameters (N = n)."""
    rng = np.random.default_rng(seed)
    chain = make_chain(n)
    pos = random_bent_chain(rng, n, chain.b, bend=bend)
    eta = rng.uniform(0.3, 3.0, n)
    return rng, chain, pos, eta


def test_drag_parallel_and_perpendicular_coefficients():
    rng, chain, pos, eta = _bent()
    n = chain.n
    t = tangents(pos)
    nrm = np.stack([-t[:, 1], t[:, 0]], axis=1)
    xi_perp, xi_par = chain.b, chain.b / FRICTION_RATIO
    f = np.empty_like(pos)
    speed = rng.uniform(-2, 2, (n, 1))
    drag_forces(chain, pos, speed * t, eta, f)                    # along the tangent
    np.testing.assert_allclose(f, -(eta * xi_par)[:, None] * speed * t, rtol=1e-13, atol=1e-15)
    drag_forces(chain, pos, speed * nrm, eta, f)                  # across it
    np.testing.assert_allclose(f, -(eta * xi_perp)[:, None] * speed * nrm, rtol=1e-13, atol=1e-15)
    a, c = rng.normal(size=(n, 1)), rng.normal(size=(n, 1))       # and any superposition
    drag_forces(chain, pos, a * t + c * nrm, eta, f)
    want = -eta[:, None] * (xi_par * a * t + xi_perp * c * nrm)
    np.testing.assert_allclose(f, want, rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("n", [3, 10, 50])
def test_rigid_rod_rotational_drag_is_exact(n):
    rng = np.random.default_rng(n)
    chain = make_chain(n)
    b = chain.b
    xi_perp = b                                                   # per bead at eta0
    theta, centre, rate = rng.uniform(0, TWO_PI), rng.normal(size=2), rng.uniform(0.2, 3.0)
    pos = rod(n, b, theta, *centre)
    exact = xi_perp * b**2 * n * (n**2 - 1) / 12.0                # sum_i xi_perp d_i^2, d_i = (i - (n-1)/2) b
    assert theory.rod_rotational_drag(xi_perp, b, n) == pytest.approx(exact, rel=1e-14)
    # the torque of the drag on a rigid rotation about the centre
    rel = pos - centre
    vel = rate * np.stack([-rel[:, 1], rel[:, 0]], axis=1)
    f = np.empty_like(pos)
    drag_forces(chain, pos, vel, np.ones(n), f)
    torque = np.sum(rel[:, 0] * f[:, 1] - rel[:, 1] * f[:, 0])
    assert torque == pytest.approx(-exact * rate, rel=1e-12)
    assert fits.rotational_friction(chain, pos, np.ones(n), rate) == pytest.approx(exact, rel=1e-12)
    assert fits.rotational_friction(chain, pos, np.full(n, 2.5)) == pytest.approx(2.5 * exact, rel=1e-12)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_friction_blocks_are_the_rft_tensor(seed):
    """The implicit integrator's friction xi_i = eta_i (xi_perp n n^T + xi_par t t^T), the tangent
    along the central difference r_{i+1} - r_{i-1} (r_1 - r_0 and r_{N-1} - r_{N-2} at the ends),
    on a strongly bent chain, where a forward bond r_{i+1} - r_i would differ by O(bend)."""
    _, chain, pos, eta = _bent(seed, n=12, bend=1.0)
    xi = np.empty((chain.n, 3))
    friction_blocks(chain, pos, eta, xi)
    want = rft_tensors(pos, eta, chain.b, chain.b / FRICTION_RATIO)
    np.testing.assert_allclose(xi[:, 0], want[:, 0, 0], rtol=1e-13, atol=1e-16)
    np.testing.assert_allclose(xi[:, 1], want[:, 0, 1], rtol=1e-13, atol=1e-16)
    np.testing.assert_allclose(xi[:, 2], want[:, 1, 1], rtol=1e-13, atol=1e-16)
    # the same law as the drag forces: f_i = -xi_i v_i
    v = np.random.default_rng(seed + 10).normal(size=(chain.n, 2))
    f = np.empty_like(v)
    drag_forces(chain, pos, v, eta, f)
    np.testing.assert_allclose(f, -np.einsum("nij,nj->ni", want, v), rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("h", [1e-6, 1e-5, 2e-4, 3e-3])
def test_friction_decays_are_the_exact_exponentials(h):
    """dec_i = (exp(-eta_i xi_par h / m), exp(-eta_i xi_perp h / m)): eta xi h / m from 2e-4 to 8
    covers the short series (below 0.02) and exp. The series is exp to 6 terms: 1e-13 relative."""
    chain = make_chain(30)
    eta = np.linspace(0.05, 3.0, 30)
    dec = np.empty((30, 2))
    friction_decays(chain, eta, h, dec)
    m = 1e-3 * chain.b                                           # m / (xi_perp b) = 1e-3 tau
    xi_perp, xi_par = chain.b, chain.b / FRICTION_RATIO
    np.testing.assert_allclose(dec[:, 0], np.exp(-eta * xi_par * h / m), rtol=1e-12)
    np.testing.assert_allclose(dec[:, 1], np.exp(-eta * xi_perp * h / m), rtol=1e-12)


def test_exact_friction_step_decays_tangential_and_normal_parts():
    """v <- d_t (v . t) t + d_n (v . n) n, t the central-difference unit tangent."""
    rng, chain, pos, eta = _bent(3, n=11, bend=1.0)
    n = chain.n
    t = tangents(pos)
    nrm = np.stack([-t[:, 1], t[:, 0]], axis=1)
    v0 = rng.normal(size=(n, 2))
    dec = np.stack([rng.uniform(0.1, 0.9, n), rng.uniform(0.1, 0.9, n)], axis=1)   # (d_t, d_n) per bead
    v = v0.copy()
    exact_friction_step(pos, v, dec)
    vt, vn = np.sum(v0 * t, axis=1), np.sum(v0 * nrm, axis=1)
    want = (dec[:, 0] * vt)[:, None] * t + (dec[:, 1] * vn)[:, None] * nrm
    np.testing.assert_allclose(v, want, rtol=1e-12, atol=1e-14)


def test_exact_friction_step_solves_m_dv_dt_equals_drag():
    """Over a step h, m dv/dt = -Xi v has the solution v(h) = expm(-Xi h / m) v(0) per bead
    (scipy's matrix exponential of the RFT tensor written out here): friction_decays followed by
    exact_friction_step must reproduce it, for steps from 1e-3 to 3 friction times m / xi."""
    rng, chain, pos, eta = _bent(5, n=10, bend=1.0)
    n = chain.n
    xi = rft_tensors(pos, eta, chain.b, chain.b / FRICTION_RATIO)
    v0 = rng.normal(size=(n, 2))
    for h in (1e-6, 1e-4, 3e-3):
        dec = np.empty((n, 2))
        friction_decays(chain, eta, h, dec)
        v = v0.copy()
        exact_friction_step(pos, v, dec)
        want = np.stack([expm(-xi[i] * h / chain.mass) @ v0[i] for i in range(n)])
        np.testing.assert_allclose(v, want, rtol=1e-10, atol=1e-13)


@pytest.mark.parametrize("direction", ["along", "across", "oblique"])
def test_straight_rod_coasts_the_rft_distance(direction):
    """A passive straight rod (Ac = 0) launched with velocity v0 in a uniform field coasts the
    distance v0 m / xi: m / xi_par along its axis, m / xi_perp across it (1.81x shorter), so an
    oblique launch is deflected towards the axis. verlet's friction step is exact and a straight rod
    at rest length feels no conservative force; the sum of the velocity-Verlet drifts differs from
    the integral by O((xi dt / m)^2) ~ 1e-4 at the default step (xi / m = 1000 / tau)."""
    theta = 0.4
    scene = load_scene("paper-symmetric", {"flagellum.beads": 8, "flagellum.amplitude": 0.0, "flagellum.c0": 0.0,
                                           "field.kind": "uniform", "field.alpha": 0.0, "integrator.kind": "verlet",
                                           "initial.theta": theta, "run.beats": 3, "run.samples_per_beat": 4})
    sw = Swimmers(scene)
    axis = np.array([math.cos(theta), math.sin(theta)])
    normal = np.array([-axis[1], axis[0]])
    beta = {"along": 0.0, "across": math.pi / 2, "oblique": math.pi / 4}[direction]
    v0 = 0.5 * (math.cos(beta) * axis + math.sin(beta) * normal)
    start = sw.pos[0].copy()
    sw.vel[0] = v0
    sw.advance(1, 4)                                            # 1 tau = 1000 friction times
    m = 1e-3 / (sw.chain.n - 1)                                 # m / (xi_perp b) = 1e-3 tau, xi_perp b = b
    b = 1.0 / (sw.chain.n - 1)
    xi_perp, xi_par = b, b / FRICTION_RATIO
    want = m * ((v0 @ axis) / xi_par * axis + (v0 @ normal) / xi_perp * normal)
    disp = (sw.pos[0] - start).mean(axis=0)
    np.testing.assert_allclose(disp, want, rtol=0, atol=3e-4 * np.linalg.norm(want))
    np.testing.assert_allclose(sw.pos[0] - start, np.broadcast_to(disp, start.shape), rtol=0,
                               atol=1e-9 * np.linalg.norm(want))       # rigid: no bending, no rotation
    # and it has stopped (round-off bond forces k ~ 1e4 keep velocities ~ 1e-12 alive)
    assert np.abs(sw.vel[0]).max() < 1e-9 * np.linalg.norm(v0)
