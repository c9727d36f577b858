"""The error estimates of ``viscogym measure --json`` against the error itself: the same scene
measured at a resolution where the time step no longer matters (Richardson's estimate of a
second-order integrator should match the true error, not merely bound it)."""
import pytest

from viscogym.analysis.measure import measure, resolution_error
from viscogym.simulation import load_scene

REFERENCE_STEPS = 1536


@pytest.mark.parametrize("steps", [64, 128])
def test_the_estimate_matches_the_error_against_a_converged_run(steps):
    over = {"flagellum.beads": 20, "integrator.steps_per_beat": steps, "run.beats": 6}
    scene = load_scene("viscotaxis-paper", over)
    result = measure(scene)
    estimate = resolution_error(scene, result)
    converged = measure(load_scene("viscotaxis-paper", {**over, "integrator.steps_per_beat": REFERENCE_STEPS}))
    for key in ("omega_tau", "omega1_tau", "speed"):
        actual = abs(result[key] - converged[key])
        assert 0.7 * actual <= estimate[key + "_err"] <= 1.4 * actual, (key, estimate[key + "_err"], actual)


def test_a_noisy_scene_has_no_resolution_estimate():
    scene = load_scene("viscotaxis-noisy", {"flagellum.beads": 12, "run.beats": 4})
    assert set(resolution_error(scene, measure(scene)).values()) == {None}


def test_a_tolerance_scene_is_estimated_at_twice_the_steps_it_chose(monkeypatch):
    """integrator.tolerance picks the steps per beat; the estimate's second run takes twice those
    steps (it once set integrator.steps_per_beat beside the tolerance, which the schema refuses)."""
    from viscogym.analysis import measure as measure_mod
    from viscogym.analysis import tolerance as tol_mod
    from viscogym.analysis.tolerance import richardson

    monkeypatch.setattr(tol_mod, "LADDER", (32, 64))
    monkeypatch.setattr(tol_mod, "MAX_STEPS", 64)
    measure_mod._steps.cache_clear()
    over = {"flagellum.beads": 10, "run.beats": 4}
    scene = load_scene("viscotaxis-paper", {**over, "integrator.tolerance": 0.05})
    steps, _ = measure_mod.steps_for_tolerance(scene)
    result = measure(scene)
    estimate = resolution_error(scene, result)
    finer = measure(load_scene("viscotaxis-paper", {**over, "integrator.steps_per_beat": 2 * steps}))
    for key in ("omega_tau", "omega1_tau", "speed"):
        assert estimate[key + "_err"] == richardson(scene.bdf_order) * abs(result[key] - finer[key])
    measure_mod._steps.cache_clear()
