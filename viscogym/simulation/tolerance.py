"""Accuracy asked as a tolerance: how the implicit integrator gets the steps per beat that keep a
scene's beat-averaged motion within ``integrator.tolerance`` (relative) of converged.

Those steps are found by measuring the integrator's own error on the scene's flagellum (a pilot,
:func:`viscogym.analysis.measure.steps_for_tolerance`). That is a measurement, above this layer,
so it is passed to the swimmers that need it (``Swimmers(scene, steps_for_tolerance=...)``; the
environments, ``viscogym measure`` and the benchmarks pass it); this module holds what both layers
share: the margin and the warning.
"""
from __future__ import annotations

MARGIN = 0.5
"""The pilot's estimate must be below MARGIN x tolerance: Richardson's estimate is itself approximate
at the coarse steps of stiff flagella (at Sp^4 = 1e4 it read 1.0 % where the error was 1.24 %)."""


class ToleranceWarning(UserWarning):
    """The tolerance cannot be met within the most steps per beat allowed: the run goes on at that many."""


def tolerance_met(error: float, tolerance: float) -> bool:
    """Whether the pilot's error estimate ``error`` meets ``tolerance`` (with the MARGIN)."""
    return error <= MARGIN * tolerance
