"""integrator.tolerance: the steps per beat it picks keep measure's Omega1, Omega and speed within
the tolerance of a converged run (2048 steps per beat), checked independently of the pilot at points
across the supported range; the scene rules and the warning when the tolerance cannot be met."""
import math
import warnings

import pytest

from viscogym.analysis.measure import measure
from viscogym.simulation import SceneError, load_scene
from viscogym.analysis import measure as measure_mod
from viscogym.analysis import tolerance as tol_mod
from viscogym.simulation.swimmers import Swimmers
from viscogym.simulation.scene import SWIM_SPEED_BOUND

CONVERGED = 2048

POINTS = [
    {"flagellum.sp4": 1e4},                                      # floppy: the coarse steps are worst here
    {"flagellum.sp4": 1.0, "flagellum.beads": 10},
    {"flagellum.amplitude": 12.6},
    {"flagellum.wavelength": 0.25, "flagellum.beads": 30},
    {"flagellum.wavelength": 4.0, "flagellum.c0": -1.0},
]


@pytest.mark.slow
@pytest.mark.parametrize("over", POINTS, ids=lambda o: ",".join(f"{k.split('.')[1]}={v:g}" for k, v in o.items()))
def test_tolerance_one_percent_is_met_against_a_converged_run(over):
    base = {"flagellum.beads": 20, **over}
    result = measure(load_scene("viscotaxis-paper", {**base, "integrator.tolerance": 0.01}))
    ref = measure(load_scene("viscotaxis-paper", {**base, "integrator.steps_per_beat": CONVERGED}))
    for key in ("omega_tau", "speed") + (("omega1_tau",) if base.get("flagellum.c0", 0.0) == 0.0 else ()):
        assert abs(result[key] - ref[key]) <= 0.01 * abs(ref[key]), (key, result[key], ref[key])


def test_tolerance_and_steps_are_exclusive_and_implicit_only():
    with pytest.raises(SceneError, match="set one of them"):
        load_scene("viscotaxis", {"integrator.tolerance": 0.01, "integrator.steps_per_beat": 64})
    with pytest.raises(SceneError, match="only for integrator.kind = 'implicit'"):
        load_scene("paper-symmetric", {"integrator.tolerance": 0.01})
    with pytest.raises(SceneError, match="integrator.tolerance"):
        load_scene("viscotaxis", {"integrator.tolerance": 0.0})


def test_sigma_range_covers_the_fields_reach():
    sc = load_scene("viscotaxis", {"flagellum.sp4": 100.0, "field.kind": "linear", "field.floor": 0.05})
    lo, hi = tol_mod.sigma_range(sc)
    reach = SWIM_SPEED_BOUND * 200
    assert lo == pytest.approx(2.0 + math.log10(0.05))
    assert hi == pytest.approx(2.0 + math.log10(1.0 + 0.4 * reach))
    lo, hi = tol_mod.sigma_range(load_scene("viscotaxis"))             # exponential, alpha 0.4, min_eta 0.05
    assert (lo, hi) == (pytest.approx(2.0 + math.log10(0.05)), pytest.approx(min(4.0, 2.0 + 0.4 * reach / math.log(10.0))))
    assert tol_mod.sigma_range(load_scene("viscotaxis-paper")) == (2.0, 2.0)  # comoving: eta0 at the centre
    assert tol_mod.sigma_range(load_scene("viscotaxis", {"flagellum.sp4": 5e4, "field.kind": "uniform"})) == (4.0, 4.0)


def test_an_unreachable_tolerance_runs_at_the_finest_step_with_a_warning(monkeypatch):
    monkeypatch.setattr(tol_mod, "LADDER", (32, 64))
    monkeypatch.setattr(tol_mod, "MAX_STEPS", 64)
    measure_mod._steps.cache_clear()
    scene = load_scene("viscotaxis-paper", {"flagellum.beads": 10, "integrator.tolerance": 1e-4})
    with pytest.warns(tol_mod.ToleranceWarning, match="not met at the most steps allowed"):
        sw = Swimmers(scene, 1, steps_for_tolerance=measure_mod.steps_for_tolerance)
    assert sw.steps_per_beat == 64 and sw.tolerance_error > 0.5e-4
    measure_mod._steps.cache_clear()


def test_the_same_scene_gets_the_same_steps_without_a_second_pilot(monkeypatch):
    scene = load_scene("viscotaxis-paper", {"flagellum.beads": 10, "integrator.tolerance": 0.02})
    first = Swimmers(scene, 1, steps_for_tolerance=measure_mod.steps_for_tolerance).steps_per_beat
    monkeypatch.setattr(tol_mod, "pilot_error", lambda *a: pytest.fail("piloted twice"))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert Swimmers(scene, 3, steps_for_tolerance=measure_mod.steps_for_tolerance).steps_per_beat == first


def test_swimmers_of_a_tolerance_scene_without_the_pilot_say_what_to_pass():
    """The simulation layer does not reach up to the measurement: a tolerance scene's Swimmers
    without ``steps_for_tolerance`` are refused in one line that names it."""
    scene = load_scene("viscotaxis-paper", {"flagellum.beads": 10, "integrator.tolerance": 0.02})
    with pytest.raises(SceneError) as err:
        Swimmers(scene, 1)
    assert "\n" not in str(err.value) and "steps_for_tolerance=viscogym.analysis.measure.steps_for_tolerance" in str(err.value)


def test_environments_report_the_tolerance_in_info(monkeypatch):
    import gymnasium as gym
    import numpy as np

    env = gym.make("Viscotaxis-v0", beads=10, overrides={"integrator.tolerance": 0.02})
    _, info = env.reset(seed=0)
    assert info["tolerance_met"] is True and 0 < info["tolerance_error"] <= 0.01
    monkeypatch.setattr(tol_mod, "LADDER", (32,))
    monkeypatch.setattr(tol_mod, "MAX_STEPS", 32)
    measure_mod._steps.cache_clear()
    with pytest.warns(tol_mod.ToleranceWarning):
        venv = gym.make_vec("Viscotaxis-v0", num_envs=2, beads=10, overrides={"integrator.tolerance": 1e-4})
    _, infos = venv.reset(seed=0)
    _, _, _, _, infos = venv.step(np.zeros((2, 1), np.float32))
    assert not infos["tolerance_met"].any() and infos["_tolerance_met"].all()
    measure_mod._steps.cache_clear()
