"""Accuracy asked as a tolerance: how the implicit integrator gets the steps per beat that keep a
scene's beat-averaged motion within ``integrator.tolerance`` (relative) of converged.

Those steps are found by measuring the integrator's own error on the scene's flagellum (a pilot,
:mod:`viscogym.analysis.tolerance`). That is a measurement, above this layer, so Swimmers ask
:func:`steps_for_tolerance` here, and the package installs the pilot with :func:`use_pilot` when
it is imported (``viscogym/__init__.py``).
"""
from __future__ import annotations

from typing import Callable

from viscogym.simulation.scene import Scene

MARGIN = 0.5
"""The pilot's estimate must be below MARGIN x tolerance: Richardson's estimate is itself approximate
at the coarse steps of stiff flagella (at Sp^4 = 1e4 it read 1.0 % where the error was 1.24 %)."""

_pilot: Callable[[Scene], tuple[int, float]] | None = None


class ToleranceWarning(UserWarning):
    """The tolerance cannot be met within the most steps per beat allowed: the run goes on at that many."""


def tolerance_met(error: float, tolerance: float) -> bool:
    """Whether the pilot's error estimate ``error`` meets ``tolerance`` (with the MARGIN)."""
    return error <= MARGIN * tolerance


def use_pilot(pilot: Callable[[Scene], tuple[int, float]]) -> None:
    """Install ``pilot(scene) -> (steps per beat, estimated error)``, the measurement behind
    :func:`steps_for_tolerance`."""
    global _pilot
    _pilot = pilot


def steps_for_tolerance(scene: Scene) -> tuple[int, float]:
    """(steps per beat, the pilot's error estimate at it) for ``scene``'s integrator.tolerance."""
    if _pilot is None:
        raise RuntimeError("integrator.tolerance: no pilot installed (import viscogym first)")
    return _pilot(scene)
