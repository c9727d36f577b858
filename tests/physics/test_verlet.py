"""The paper's inertial integrator (velocity Verlet + exact friction step) against analytic
references: energy conservation of its conservative part (second order, no drift), and the decay of
the lowest bending mode of a passive rod with bead inertia, the root of m s^2 - xi s + K = 0."""
from __future__ import annotations

import math

import numpy as np
import pytest

from tests.physics.reference import TWO_PI, energy_reference, lowest_bending_mode, make_chain, random_bent_chain
from tests.physics.test_forces import relaxation_rate
from viscogym.physics.params import Field, Noise, Record, State, Steps, UNIFORM, field_params
from viscogym.physics.verlet import verlet_advance


def _run_frictionless(chain, pos0, vel0, c0, dt, calls, steps_per_call):
    """verlet_advance with xi = 0 (the friction step is the identity): energy after every call."""
    state = State(pos0[None].copy(), vel0[None].copy(), np.zeros((1,) + pos0.shape), np.zeros((1,) + pos0.shape),
                  np.zeros((1,) + pos0.shape),
                  np.zeros(1),
                  np.array([c0]), np.zeros(1), np.zeros(1, np.uint64), np.zeros(1, np.int64))
    field = Field(UNIFORM, field_params(1, 0.0, math.pi / 2, 0.05))
    energies = []
    for _ in range(calls):
        rec = Record(np.zeros((1, 1)), np.zeros((1, 1, 2)), np.zeros(1), np.zeros(1, np.int64),
                     np.zeros(1, np.int64), np.zeros(1, np.int64))
        verlet_advance(chain, field, Noise(0.0), Steps(dt, 1, steps_per_call), state, rec)
        assert rec.status[0] == 0
        p, v = state.pos[0], state.vel[0]
        energies.append(energy_reference(p, 0.0, c0, chain.ac, chain.omega, chain.q, chain.b, chain.k, chain.kappa)
                        + 0.5 * chain.mass * np.sum(v * v))
    return np.array(energies)


def test_conservative_part_conserves_energy_to_second_order():
    """Without friction and without the beat (Ac = 0, so U does not depend on t), velocity Verlet
    keeps the energy within O(dt^2) of its start, without drift: halving dt shrinks the largest
    deviation 4x (ratio 3.5 .. 4.5), and the deviation at the stability bound is below 1 %."""
    n = 10
    chain = make_chain(n, ac=0.0)._replace(xi_perp=0.0, xi_par=0.0)
    pos0 = random_bent_chain(np.random.default_rng(4), n, chain.b, bend=0.3, stretch=0.002)
    vel0 = np.zeros_like(pos0)
    c0 = 1.5
    e0 = energy_reference(pos0, 0.0, c0, chain.ac, chain.omega, chain.q, chain.b, chain.k, chain.kappa)
    bound = math.sqrt(chain.mass / (4 * chain.k + 16 * chain.kappa / chain.b**3))   # docs/numerics.md
    devs = []
    for dt in (0.5 * bound, 0.25 * bound):
        steps = round(0.5 * bound / dt) * 50
        e = _run_frictionless(chain, pos0, vel0, c0, dt, 40, steps)
        devs.append(np.abs(e - e0).max() / e0)
    assert devs[0] < 1e-2
    assert 3.5 < devs[0] / devs[1] < 4.5, devs


def test_bending_mode_relaxes_with_bead_inertia():
    """m h'' = -K h - xi h' per mode (K = (kappa / b^3) mu, xi = xi_perp b, m = 1e-3 xi_perp b tau):
    the slow root s = (xi - sqrt(xi^2 - 4 m K)) / (2 m), 3 % above the overdamped kappa mu / (xi b^3)
    at Sp^4 = 100, N = 20. verlet's step is ~1e-5 tau: its own error is negligible; tolerance 5e-4
    (geometric nonlinearity of the 1e-2 L displacement, ~1e-4)."""
    n = 20
    rate, chain = relaxation_rate(n, integrator="verlet")
    mu, _ = lowest_bending_mode(n)
    b = 1.0 / (n - 1)
    kappa = TWO_PI / 100.0
    m, xi, stiff = 1e-3 * b, b, kappa / b**3 * mu
    want = (xi - math.sqrt(xi * xi - 4 * m * stiff)) / (2 * m)
    assert want / (stiff / xi) - 1 > 0.02                    # the inertia is resolved, not negligible
    assert rate == pytest.approx(want, rel=5e-4)
