"""The implicit overdamped integrator against independent references: finite differences of the
forces, a dense linear solve, its own dt -> 0 limit (order of convergence), and the paper's
inertial verlet integrator in the m -> 0 limit."""
import math

import numpy as np
import pytest

from viscogym.analysis.fits import beat_average, rotation_rate
from viscogym.physics.forces import conservative_forces
from viscogym.physics.implicit import HALF_BAND, assemble_jacobian, band_factor, band_lu_solve, band_storage
from viscogym.simulation.model import Physics
from viscogym.simulation.scene import load_scene
from viscogym.simulation.swimmers import Swimmers, straight_rod


def _scene(**over):
    base = {"flagellum.beads": 20, "integrator.kind": "implicit", "run.beats": 10, "run.transient": 2}
    return load_scene("paper-symmetric", {**base, **over})


def _omega1(scene) -> float:
    sw = Swimmers(scene)
    s = sw.advance(scene.run.beats)
    om, th = rotation_rate(beat_average(s.theta, s.samples_per_beat), scene.run.transient)
    return float(om[0] / (scene.field.alpha * np.cos(th[0])))


def _dense(band, m):
    a = np.zeros((m, m))
    for r in range(m):
        for off in range(-HALF_BAND, HALF_BAND + 1):
            if 0 <= r + off < m:
                a[r, r + off] = band[r, off + HALF_BAND]
    return a


def test_jacobian_is_minus_force_derivative():
    """assemble_jacobian(c = 0) equals -dF/dr by central finite differences (bent, stretched chain)."""
    phys = Physics.from_scene(_scene(**{"flagellum.c0": 0.7, "flagellum.beads": 9}))
    rng = np.random.default_rng(3)
    pos = straight_rod(phys.n, phys.b, 0.4, 0.1, -0.2) + 0.1 * phys.b * rng.standard_normal((phys.n, 2))
    t, kb3 = 0.37, phys.kappa / phys.b**3
    rot = np.empty((phys.n - 2, 2))
    f = np.empty_like(pos)

    def forces(p):
        conservative_forces(p, t, phys.c0, phys.ac, phys.omega, phys.q, phys.b, phys.k, kb3, rot, f)
        return f.ravel().copy()

    m = 2 * phys.n
    fd = np.zeros((m, m))
    h = 1e-7 * phys.b
    for j in range(m):
        dp = np.zeros(m)
        dp[j] = h
        fd[:, j] = -(forces((pos.ravel() + dp).reshape(-1, 2)) - forces((pos.ravel() - dp).reshape(-1, 2))) / (2 * h)
    forces(pos)  # leaves rot at this t for the assembly
    band, _ = band_storage(phys.n)
    assemble_jacobian(pos, rot, phys.k, phys.b, kb3, np.zeros((phys.n, 3)), 0.0, band)
    jac = _dense(band, m)
    assert np.allclose(jac, jac.T, atol=1e-9 * np.abs(jac).max())
    assert np.abs(jac - fd).max() < 1e-5 * np.abs(fd).max()


def test_band_solver_matches_dense_solve():
    """The symmetric banded factorisation (the Jacobian is symmetric) against numpy's dense solve,
    on an indefinite matrix as the Jacobian can be (compressed bonds)."""
    rng = np.random.default_rng(7)
    n = 12
    m = 2 * n
    dense = np.zeros((m, m))
    for r in range(m):
        for c in range(r, min(m, r + HALF_BAND + 1)):
            dense[r, c] = dense[c, r] = rng.standard_normal()
    dense += np.diag(np.where(np.arange(m) % 3 == 0, -20.0, 20.0))
    band, rhs = band_storage(n)
    for r in range(m):
        for c in range(max(0, r - HALF_BAND), min(m, r + HALF_BAND + 1)):
            band[r, c - r + HALF_BAND] = dense[r, c]
    a = _dense(band, m)
    assert np.array_equal(a, dense)
    x = rng.standard_normal(m)
    rhs[:m] = a @ x
    assert band_factor(band, m)
    band_lu_solve(band, rhs, m)
    assert np.allclose(rhs[:m], x, rtol=0, atol=1e-12)


def test_second_order_in_dt():
    """Omega1 errors against a 1024-steps reference shrink as dt^2 (observed order 1.7 .. 2.3)."""
    ref = _omega1(_scene(**{"integrator.steps_per_beat": 1024}))
    errs = [abs(_omega1(_scene(**{"integrator.steps_per_beat": s})) - ref) for s in (64, 128, 256)]
    orders = [math.log2(errs[i] / errs[i + 1]) for i in range(2)]
    assert all(1.7 < p < 2.3 for p in orders), orders


def test_default_steps_within_one_percent_of_converged():
    for n in (20, 50):
        ref = _omega1(_scene(**{"flagellum.beads": n, "integrator.steps_per_beat": 1024}))
        default = _omega1(_scene(**{"flagellum.beads": n}))
        assert abs(default / ref - 1) < 0.01


@pytest.fixture(scope="module")
def verlet_vs_implicit():
    over = {"flagellum.beads": 30, "run.beats": 8}
    imp = _omega1(_scene(**over, **{"integrator.steps_per_beat": 512}))
    heavy = _omega1(_scene(**over, **{"integrator.kind": "verlet", "flagellum.mass": 1e-3}))
    light = _omega1(_scene(**over, **{"integrator.kind": "verlet", "flagellum.mass": 2.5e-4}))
    return imp, heavy, light


def test_implicit_agrees_with_verlet_at_n30(verlet_vs_implicit):
    imp, heavy, _ = verlet_vs_implicit
    assert abs(heavy / imp - 1) < 0.01


def test_verlet_mass_effect_vanishes_as_mass_goes_to_zero(verlet_vs_implicit):
    """The remaining verlet-implicit difference is the bead mass: 4x lighter, about 4x smaller."""
    imp, heavy, light = verlet_vs_implicit
    ratio = (heavy - imp) / (light - imp)
    assert 2.0 < ratio < 8.0, ratio
