"""The tolerance controller's choice (analysis.tolerance.choose_steps) against synthetic error laws:
the chosen count is the smallest rung of the ladder whose error estimate meets MARGIN x tolerance,
found here by trying every rung."""
import numpy as np
import pytest

from viscogym.analysis.tolerance import LADDER, choose_steps, pilot_error
from viscogym.simulation.tolerance import MARGIN

TRUE = np.array([0.004, 0.02, 0.15])          # Omega, Omega1, v of a converged run


def law(amplitudes, order, extra=0.0):
    """motion(sigma, c0, n) = TRUE (1 + a(sigma) n^-order + extra n^-(order + 1)): an error that
    falls as n^-order, with a higher-order part that makes the prediction from one rung inexact."""
    def motion(sigma, c0, n):
        a = amplitudes[sigma] * (1.0 + c0)
        return TRUE * (1.0 + a * n ** -order + extra * n ** -(order + 1))
    return motion


def smallest(motion, sigmas, c0s, tol, order):
    for n in LADDER:
        if max(pilot_error(motion, s, c0s, n, order) for s in sigmas) <= MARGIN * tol:
            return n
    return LADDER[-1]


@pytest.mark.parametrize("order", [2, 3])
@pytest.mark.parametrize("tol", [0.05, 0.01, 0.003, 0.001, 3e-4])
@pytest.mark.parametrize("amps, extra", [({0.0: 50.0}, 0.0), ({0.0: 5.0, 2.0: 400.0}, 0.0),
                                         ({0.0: 50.0, 4.0: 2000.0}, 3.0e4), ({1.0: 1.0}, -2.0e3)])
def test_the_chosen_count_is_the_smallest_rung_that_meets_the_target(order, tol, amps, extra):
    motion = law(amps, order, extra)
    sigmas, c0s = tuple(amps), (0.0, 0.3)
    steps, err = choose_steps(motion, list(LADDER), sigmas, c0s, tol, order)
    assert steps == smallest(motion, sigmas, c0s, tol, order)
    if steps < LADDER[-1]:
        assert err <= MARGIN * tol
