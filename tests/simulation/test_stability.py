"""Stability at the extremes: each run stays finite, keeps every bond within 1 % of b at every
sample, and agrees with an analytic, symmetric or converged (4x finer dt) reference."""
from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from viscogym.analysis.fits import beat_amplitude, beat_average, rotation_rate, swimming_speed
from viscogym.simulation.scene import load_scene
from viscogym.simulation.swimmers import SubdividedStepWarning, Swimmers


def _scene(order=2, **over):
    base = {"flagellum.beads": 30, "integrator.kind": "implicit", "integrator.order": order, "run.beats": 8,
            "run.transient": 2}
    return load_scene("paper-symmetric", {**base, **over})


@pytest.fixture(params=[2, 3], ids=["BDF2", "BDF3"])
def order(request):
    """Each implicit extreme at both BDF orders, each at its default steps per beat."""
    return request.param


def _run(scene, beats=None):
    from viscogym.analysis.measure import steps_for_tolerance

    sw = Swimmers(scene, steps_for_tolerance=steps_for_tolerance)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SubdividedStepWarning)
        s = sw.advance(beats or scene.run.beats)
    assert np.isfinite(s.theta).all() and np.isfinite(s.com).all() and np.isfinite(sw.pos).all()
    assert sw.max_strain[0] < 0.01, f"bond strain {sw.max_strain[0]:.2%}"
    spb = s.samples_per_beat
    om, th = rotation_rate(beat_average(s.theta, spb), scene.run.transient)
    alpha = scene.field.alpha if scene.field.kind == "comoving" else math.nan
    return {"omega": float(om[0]), "omega1": float(om[0] / (alpha * math.cos(th[0]))), "theta": float(th[0]),
            "speed": float(swimming_speed(s.com, spb, scene.run.transient)[0]), "sw": sw, "samples": s}


def _converged(over, quantity, rtol, order=2):
    """The run at the default step agrees with the same run at 512 steps (4x BDF2's default)."""
    coarse = _run(_scene(order, **over))
    fine = _run(_scene(order, **over, **{"integrator.steps_per_beat": 512}))
    assert abs(coarse[quantity] - fine[quantity]) <= rtol * abs(fine[quantity])
    return coarse


def _eta(sw, points):
    """eta / eta0 at absolute points in swimmer 0's field (exp of Swimmers.log_viscosity)."""
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    return np.exp(sw.log_viscosity(points, idx=np.zeros(len(points), dtype=int)))


def test_comoving_alpha_09_is_still_linear_response(order):
    """Omega is odd in alpha: Omega(0.9)/0.9 stays within 3 % of Omega(0.4)/0.4 and positive."""
    w9 = _run(_scene(order, **{"field.alpha": 0.9}))["omega"] / 0.9
    w4 = _run(_scene(order, **{"field.alpha": 0.4}))["omega"] / 0.4
    assert w9 > 0 and abs(w9 / w4 - 1) < 0.03


def test_linear_field_from_floor_to_twenty(order):
    """A steep absolute field: the body spans eta = 0.05 (floor) .. >= 20 during the run."""
    over = {"field.kind": "linear", "field.alpha": 20.0, "field.floor": 0.05,
            "initial.theta": math.pi / 2, "initial.y": 0.2}
    start = Swimmers(_scene(order, **over))
    r = _converged(over, "speed", 0.02, order=order)
    assert min(_eta(start, start.pos[0])) == pytest.approx(0.05, rel=1e-12) and max(_eta(r["sw"], r["sw"].pos[0])) >= 20.0


def test_exponential_field_three_decades_along_the_path(order):
    over = {"field.kind": "exponential", "field.alpha": 4.0, "field.direction": 0.0, "initial.x": -1.5,
            "run.beats": 20, "flagellum.sp4": 400.0, "env.min_eta": 2e-3}   # Sp^4 eta / eta0 from 1 up (BDF3: >= 0.1)
    r = _converged(over, "speed", 0.02, order=order)
    eta_path = _eta(r["sw"], r["samples"].com[0])
    assert max(eta_path) / _eta(r["sw"], [-1.5, 0.0])[0] >= 1000.0


def test_stiff_limit_sp4_1_amplitude_matches_linear_theory(order):
    """Sp^4 = 1: |h0| / L = (qL)^2 (Ac L) / sqrt((qL)^8 + Sp^8) (docs/model.md) written out, within 2 %."""
    r = _run(_scene(order, **{"flagellum.sp4": 1.0, "field.kind": "uniform"}))
    amp = beat_amplitude(r["sw"].shapes(32))[0]
    ql, acl, sp4 = 2 * math.pi, 6.28, 1.0
    assert abs(amp / (ql**2 * acl / math.sqrt(ql**8 + sp4**2)) - 1) < 0.02


def test_floppy_limit_sp4_1e4_converged(order):
    _converged({"flagellum.sp4": 1e4, "field.kind": "uniform"}, "speed", 0.02, order=order)


def test_large_amplitude_converged(order):
    _converged({"flagellum.amplitude": 12.6}, "omega1", 0.02, order=order)


def test_tight_circles_mirror_symmetric(order):
    """C0 L = +-1 in a uniform field: equal and opposite rotation (mirror y -> -y)."""
    plus = _run(_scene(order, **{"flagellum.c0": 1.0, "field.kind": "uniform"}))["omega"]
    minus = _run(_scene(order, **{"flagellum.c0": -1.0, "field.kind": "uniform"}))["omega"]
    assert plus < -0.1 and abs(plus + minus) < 1e-3 * abs(plus)


@pytest.mark.parametrize("beads", [10, 200])
def test_bead_number_extremes_converged(beads, order):
    """Omega1, not Omega: at N = 10 the straight start curls and turns by ~1.7 rad in its first beat,
    so runs of different dt leave the transient at different angles."""
    _converged({"flagellum.beads": beads}, "omega1", 0.02, order=order)


@pytest.mark.slow
def test_ten_thousand_beats_settle_up_the_gradient():
    """1e4 beats from theta = 0: the stable fixed point of the symmetric beat is theta = pi/2
    (cos theta* = -Omega0 / (Omega1 alpha) = 0, stable where Omega1 alpha sin theta* > 0)."""
    sc = _scene(**{"flagellum.beads": 20, "run.samples_per_beat": 4})
    r = _run(sc, beats=10_000)
    theta_last = beat_average(r["samples"].theta, 4)[0, -10:].mean()
    assert abs(math.remainder(theta_last - math.pi / 2, 2 * math.pi)) < 0.02


@pytest.mark.parametrize("over", [{"field.alpha": 0.9}, {"flagellum.c0": 1.0}, {"flagellum.c0": -1.0},
                                  {"flagellum.amplitude": 12.6}, {"flagellum.sp4": 1.0}])
def test_verlet_extremes_stay_bounded(over):
    """N = 12: verlet's steps per beat grow as sqrt(k / m) ~ 1 / b (and 10x at Sp^4 = 1)."""
    _run(_scene(**{"flagellum.beads": 12, "integrator.kind": "verlet", "run.beats": 3, "run.transient": 1, **over}))


CURVED = np.linspace(-1.0, 1.0, 64)   # C0 L of a batch in which folded roots were found


@pytest.mark.parametrize("over, beats", [({"flagellum.sp4": 1.0, "flagellum.c0": float(CURVED[55])}, 20),
                                         ({"flagellum.amplitude": 18.0, "flagellum.c0": float(CURVED[49])}, 30)],
                         ids=["stiff, curved", "large amplitude, curved"])
def test_no_folded_root_at_the_default_step(over, beats, order):
    """A large step can converge to a folded-over root with every bond at its rest length: the
    polarity then jumps by about pi between two samples. Without the fold check these runs did with
    BDF2 at its default 128 steps (2.7 rad at beat 19, 2.5 rad at beat 29). At the default step the
    polarity must turn between samples no faster than in the run at 512 steps (within 0.2 rad)."""
    runs = [_run(_scene(order, **over, **{"run.samples_per_beat": 16, "integrator.steps_per_beat": steps}), beats)
            for steps in (None, 512)]
    coarse, fine = (np.abs(np.diff(r["samples"].theta[0])).max() for r in runs)
    assert coarse < fine + 0.2, (coarse, fine)
