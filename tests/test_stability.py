"""Stability at the extremes: each run stays finite, keeps every bond within 1 % of b at every
sample, and agrees with an analytic or converged (4x finer dt) reference; divergence is reported
with the beat and the reason, never returned as NaN."""
import math
import warnings

import numpy as np
import pytest

from viscogym.analysis.fits import beat_amplitude, beat_average, rotation_rate, swimming_speed
from viscogym.physics.fields import viscosity_at
from viscogym.simulation.scene import SceneError, load_scene
from viscogym.simulation.swimmers import SimulationDiverged, SubdividedStepWarning, Swimmers
from viscogym.analysis.theory import beat_amplitude_vs_sp4


def _scene(**over):
    base = {"flagellum.beads": 30, "integrator.kind": "implicit", "run.beats": 8, "run.transient": 2}
    return load_scene("paper-symmetric", {**base, **over})


def _run(scene, beats=None):
    sw = Swimmers(scene)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SubdividedStepWarning)
        s = sw.advance(beats or scene.run.beats)
    assert np.isfinite(s.theta).all() and np.isfinite(s.com).all() and np.isfinite(sw.pos).all()
    assert sw.max_strain[0] < 0.01, f"bond strain {sw.max_strain[0]:.2%}"
    spb = s.samples_per_beat
    om, th = rotation_rate(beat_average(s.theta, spb), scene.run.transient)
    alpha = scene.field.alpha if scene.field.kind == "comoving" else math.nan
    return {"omega": float(om[0]), "omega1": float(om[0] / (alpha * math.cos(th[0]))), "theta": float(th[0]), "speed": float(swimming_speed(s.com, spb, scene.run.transient)[0]),
            "sw": sw, "samples": s}


def _converged(over, quantity, rtol):
    """The run at the default step agrees with the same run at 4x the steps."""
    coarse = _run(_scene(**over))
    fine = _run(_scene(**over, **{"integrator.steps_per_beat": 512}))
    assert abs(coarse[quantity] - fine[quantity]) <= rtol * abs(fine[quantity])
    return coarse


def test_comoving_alpha_09_is_still_linear_response():
    """Omega is odd in alpha: Omega(0.9)/0.9 stays within 3 % of Omega(0.4)/0.4 and positive."""
    w9 = _run(_scene(**{"field.alpha": 0.9}))["omega"] / 0.9
    w4 = _run(_scene(**{"field.alpha": 0.4}))["omega"] / 0.4
    assert w9 > 0 and abs(w9 / w4 - 1) < 0.03


def test_linear_field_from_floor_to_twenty():
    """A steep absolute field: the body spans eta = 0.05 (floor) .. >= 20 during the run."""
    over = {"field.kind": "linear", "field.alpha": 20.0, "field.floor": 0.05,
            "initial.theta": math.pi / 2, "initial.y": 0.2}
    start = Swimmers(_scene(**over))
    r = _converged(over, "speed", 0.02)
    sw = r["sw"]

    def eta(pos):
        return [viscosity_at(sw.phys.field_kind, sw.fpar[0], x, y) for x, y in pos]

    assert min(eta(start.pos[0])) == 0.05 and max(eta(sw.pos[0])) >= 20.0


def test_exponential_field_three_decades_along_the_path():
    over = {"field.kind": "exponential", "field.alpha": 4.0, "field.direction": 0.0, "initial.x": -1.5,
            "run.beats": 20}
    r = _converged(over, "speed", 0.02)
    sw, s = r["sw"], r["samples"]
    kind, fpar = sw.phys.field_kind, sw.fpar[0]
    eta_path = [viscosity_at(kind, fpar, x, y) for x, y in s.com[0]]
    start = viscosity_at(kind, fpar, -1.5, 0.0)
    assert max(eta_path) / start >= 1000.0


def test_stiff_limit_sp4_1_amplitude_matches_linear_theory():
    r = _run(_scene(**{"flagellum.sp4": 1.0, "field.kind": "uniform"}))
    amp = beat_amplitude(r["sw"].shapes(32))[0]
    assert abs(amp / beat_amplitude_vs_sp4(6.28, 2 * math.pi, 1.0) - 1) < 0.02


def test_floppy_limit_sp4_1e4_converged():
    _converged({"flagellum.sp4": 1e4, "field.kind": "uniform"}, "speed", 0.02)


def test_large_amplitude_converged():
    _converged({"flagellum.amplitude": 12.6}, "omega1", 0.02)


def test_tight_circles_mirror_symmetric():
    """C0 L = +-1 in a uniform field: equal and opposite rotation (mirror y -> -y)."""
    plus = _run(_scene(**{"flagellum.c0": 1.0, "field.kind": "uniform"}))["omega"]
    minus = _run(_scene(**{"flagellum.c0": -1.0, "field.kind": "uniform"}))["omega"]
    assert plus < -0.1 and abs(plus + minus) < 1e-3 * abs(plus)


@pytest.mark.parametrize("beads", [10, 200])
def test_bead_number_extremes_converged(beads):
    """Omega1, not Omega: at N = 10 the straight start curls and turns by ~1.7 rad in its first beat,
    so runs of different dt leave the transient at different angles."""
    _converged({"flagellum.beads": beads}, "omega1", 0.02)


def test_ten_thousand_beats_settle_up_the_gradient():
    """1e4 beats from theta = 0: the stable fixed point of the symmetric beat is theta = pi/2."""
    sc = _scene(**{"flagellum.beads": 20, "run.samples_per_beat": 4})
    r = _run(sc, beats=10_000)
    theta_last = beat_average(r["samples"].theta, 4)[0, -10:].mean()
    assert abs(math.remainder(theta_last - math.pi / 2, 2 * math.pi)) < 0.02


@pytest.mark.parametrize("over", [{"field.alpha": 0.9}, {"flagellum.c0": 1.0}, {"flagellum.c0": -1.0},
                                  {"flagellum.amplitude": 12.6}, {"flagellum.sp4": 1.0}])
def test_verlet_extremes_stay_bounded(over):
    _run(_scene(**{"flagellum.beads": 20, "integrator.kind": "verlet", "run.beats": 3, "run.transient": 1, **over}))


def test_coarse_step_is_subdivided_and_said_so():
    sw = Swimmers(_scene(**{"flagellum.beads": 10}))
    with pytest.warns(SubdividedStepWarning, match="substeps"):
        s = sw.advance(4)
    assert sw.substeps[0] > 0 and np.isfinite(s.theta).all()


def test_verlet_step_above_bound_refused():
    with pytest.raises(SceneError, match="stability bound"):
        Swimmers(_scene(**{"integrator.kind": "verlet", "integrator.steps_per_beat": 1000}))


@pytest.mark.parametrize("kind", ["verlet", "implicit"])
def test_nan_is_reported_not_returned(kind):
    sw = Swimmers(_scene(**{"flagellum.beads": 12, "integrator.kind": kind}))
    sw.advance(1)
    sw.pos[0, 3, 0] = np.nan
    with pytest.raises(SimulationDiverged, match=r"beat 1 .*(non-finite|Newton)") as err, \
            warnings.catch_warnings():
        warnings.simplefilter("ignore", SubdividedStepWarning)  # NaN fails Newton, then the substeps
        sw.advance(1)
    assert err.value.beat == 1 and err.value.swimmers == [0]


def test_unstable_step_tears_bonds_and_is_reported():
    """A verlet step forced past its stability bound (bypassing validation) blows up the springs."""
    sw = Swimmers(_scene(**{"flagellum.beads": 12, "integrator.kind": "verlet"}))
    bound_steps = 1.0 / sw.phys.verlet_dt_bound()
    sw.steps_per_beat = 32 * math.ceil(0.4 * bound_steps / 32)
    with pytest.raises(SimulationDiverged, match=r"beat 0 .*(bond strain|non-finite)"):
        sw.advance(2)
    assert not np.isfinite(sw.pos).all() or sw.max_strain[0] > 0.25
