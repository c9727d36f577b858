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
