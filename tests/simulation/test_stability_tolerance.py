"""The extremes of tests/simulation/test_stability.py in tolerance mode: with integrator.tolerance =
0.01 each run stays finite with every bond within 1 % of b, and its motion is within 1 % of the
same run at 2048 steps per beat (the converged reference, independent of the pilot)."""
import math

import pytest

from tests.simulation.test_stability import _run, _scene

EXTREMES = {
    "linear field from its floor to eta = 20": ({"field.kind": "linear", "field.alpha": 20.0, "field.floor": 0.05,
                                                 "initial.theta": math.pi / 2, "initial.y": 0.2}, "speed"),
    "exponential field over three decades": ({"field.kind": "exponential", "field.alpha": 4.0, "field.direction": 0.0,
                                              "initial.x": -1.5, "run.beats": 20}, "speed"),
    "floppy, Sp^4 = 1e4": ({"flagellum.sp4": 1e4, "field.kind": "uniform"}, "speed"),
    "stiff, Sp^4 = 1": ({"flagellum.sp4": 1.0}, "omega1"),
    "large amplitude, Ac L = 12.6": ({"flagellum.amplitude": 12.6}, "omega1"),
    "tight circles, C0 L = 1": ({"flagellum.c0": 1.0, "field.kind": "uniform"}, "omega"),
    "N = 10": ({"flagellum.beads": 10}, "omega1"),
    "N = 200": ({"flagellum.beads": 200}, "omega1"),
}


@pytest.mark.slow
@pytest.mark.parametrize("name", list(EXTREMES))
def test_extreme_in_tolerance_mode_within_one_percent_of_converged(name):
    over, quantity = EXTREMES[name]
    run = _run(_scene(**over, **{"integrator.tolerance": 0.01}))       # finite, bonds within 1 % (asserted there)
    ref = _run(_scene(**over, **{"integrator.steps_per_beat": 2048}))
    assert abs(run[quantity] - ref[quantity]) <= 0.01 * abs(ref[quantity]), (run[quantity], ref[quantity])
