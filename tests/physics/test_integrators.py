"""Order and agreement of the two integrators on the paper's swimmer: the implicit integrator
against its own dt -> 0 limit (second order, default step within 1 %) and against the paper's
inertial verlet integrator in the m -> 0 limit."""
from __future__ import annotations

import math

import numpy as np
import pytest

from viscogym.analysis.fits import beat_average, rotation_rate
from viscogym.simulation.scene import load_scene
from viscogym.simulation.swimmers import Swimmers


def _scene(**over):
    base = {"flagellum.beads": 20, "integrator.kind": "implicit", "integrator.order": 2, "run.beats": 10,
            "run.transient": 2}
    return load_scene("paper-symmetric", {**base, **over})


def _omega1(scene) -> float:
    sw = Swimmers(scene)
    s = sw.advance(scene.run.beats)
    om, th = rotation_rate(beat_average(s.theta, s.samples_per_beat), scene.run.transient)
    return float(om[0] / (scene.field.alpha * np.cos(th[0])))


def test_second_order_in_dt():
    """Omega1 errors against a 1024-steps reference shrink as dt^2 (BDF2): observed order 1.7 .. 2.3."""
    ref = _omega1(_scene(**{"integrator.steps_per_beat": 1024}))
    errs = [abs(_omega1(_scene(**{"integrator.steps_per_beat": s})) - ref) for s in (64, 128, 256)]
    orders = [math.log2(errs[i] / errs[i + 1]) for i in range(2)]
    assert all(1.7 < p < 2.3 for p in orders), orders


def test_default_steps_within_one_percent_of_converged():
    """The default steps per beat (model.IMPLICIT_DEFAULT_STEPS) keep Omega1 within 1 % of 1024 steps (docs/numerics.md)."""
    for n in (20, 50):
        ref = _omega1(_scene(**{"flagellum.beads": n, "integrator.steps_per_beat": 1024}))
        default = _omega1(_scene(**{"flagellum.beads": n}))
        assert abs(default / ref - 1) < 0.01


def _verlet_at_its_bound(over, mass):
    """verlet at its stability minimum ceil(1 / dt_bound) steps per beat, dt_bound of
    docs/numerics.md written out: converged in dt there (1x and 2x the minimum agree to 2e-5)."""
    n = over["flagellum.beads"]
    b = 1.0 / (n - 1)
    kappa = 2 * math.pi / 100.0
    k = kappa / (3.18e-4 * b * b)
    minimum = math.ceil(1.0 / math.sqrt(mass * b / (4 * k + 16 * kappa / b**3)))
    return _omega1(_scene(**over, **{"integrator.kind": "verlet", "flagellum.mass": mass,
                                     "integrator.steps_per_beat": minimum}))


@pytest.fixture(scope="module")
def verlet_vs_implicit():
    """Omega1 at N = 30 over 6 beats (fit after 2): implicit near its dt -> 0 limit, verlet at the
    default and at a 4x lighter bead mass."""
    over = {"flagellum.beads": 30, "run.beats": 6}
    imp = _omega1(_scene(**over, **{"integrator.steps_per_beat": 512}))
    return imp, _verlet_at_its_bound(over, 1e-3), _verlet_at_its_bound(over, 2.5e-4)


@pytest.mark.slow
def test_implicit_agrees_with_verlet_at_n30(verlet_vs_implicit):
    """Within 1 %: the difference is verlet's bead mass (0.4 % at m / (xi_perp b) = 1e-3 tau)."""
    imp, heavy, _ = verlet_vs_implicit
    assert abs(heavy / imp - 1) < 0.01


@pytest.mark.slow
def test_verlet_mass_effect_vanishes_as_mass_goes_to_zero(verlet_vs_implicit):
    """The remaining verlet-implicit difference is the bead mass: 4x lighter, about 4x smaller."""
    imp, heavy, light = verlet_vs_implicit
    ratio = (heavy - imp) / (light - imp)
    assert 2.0 < ratio < 8.0, ratio
