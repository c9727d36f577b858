"""The noise kernels against independent references: splitmix64 written with Python integers, the
moments of the normal law, and the geometry of a rigid rotation."""
from __future__ import annotations

import math

import numpy as np

from tests.physics.reference import random_bent_chain
from viscogym.physics.noise import next_normal, next_uniform, rotate_about_centre

MASK = (1 << 64) - 1


def splitmix64(state: int) -> tuple[int, int]:
    """(new state, output) of splitmix64 (Steele, Lea and Flood 2014), in Python integers."""
    state = (state + 0x9E3779B97F4A7C15) & MASK
    z = state
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & MASK
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & MASK
    return state, z ^ (z >> 31)


def test_uniform_stream_is_splitmix64():
    rng = np.array([12345, 2**63 + 7], dtype=np.uint64)
    for bi in range(2):
        state = int(rng[bi])
        for _ in range(50):
            state, out = splitmix64(state)
            assert next_uniform(rng, bi) == ((out >> 11) + 1) / 2.0**53
            assert int(rng[bi]) == state


def test_normal_numbers_have_the_moments_of_the_standard_normal():
    n = 200_000
    rng = np.array([2026], dtype=np.uint64)
    x = np.array([next_normal(rng, 0) for _ in range(n)])
    se = 1.0 / math.sqrt(n)
    assert abs(x.mean()) < 4 * se
    assert abs(x.var() - 1.0) < 4 * math.sqrt(2.0) * se          # Var of the sample variance: 2 / n
    assert abs(np.mean(x**4) - 3.0) < 4 * math.sqrt(96.0) * se   # Var of x^4: E x^8 - 9 = 96
    assert abs(np.mean(np.abs(x) < 1.0) - 0.682689492) < 4 * 0.47 * se


def test_rotation_about_the_centre_is_rigid_and_turns_the_polarity_by_the_angle():
    rng = np.random.default_rng(4)
    pos = random_bent_chain(rng, 12, 1.0 / 11)
    vel, other, third = rng.normal(size=pos.shape), rng.normal(size=pos.shape), rng.normal(size=pos.shape)
    p, v, o, o2 = pos.copy(), vel.copy(), other.copy(), third.copy()
    angle = 0.731
    rotate_about_centre(p, (v, o, o2), angle)
    np.testing.assert_allclose(p.mean(axis=0), pos.mean(axis=0), atol=1e-14)
    np.testing.assert_allclose(np.linalg.norm(np.diff(p, axis=0), axis=1),
                               np.linalg.norm(np.diff(pos, axis=0), axis=1), rtol=1e-13)
    pol = lambda q: math.atan2(q[0, 1] - q[-1, 1], q[0, 0] - q[-1, 0])
    assert math.isclose(math.remainder(pol(p) - pol(pos) - angle, 2 * math.pi), 0.0, abs_tol=1e-13)
    rot = np.array([[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]])
    np.testing.assert_allclose(v, vel @ rot.T, atol=1e-14)
    np.testing.assert_allclose(o, other @ rot.T, atol=1e-14)
    np.testing.assert_allclose(o2, third @ rot.T, atol=1e-14)
