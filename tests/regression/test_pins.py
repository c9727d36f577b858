"""Behaviour pinned across refactorings: trajectories of every shipped scene and env id (the
orientation model's too), tolerance mode, a grid file, and the measure output of the shipped
scenes, to 1e-12 relative (see pins.py for how they were written)."""
import json

import pytest

from tests.regression.pins import PIN_FILE, collect, differences


@pytest.mark.slow
def test_pinned_trajectories_and_measurements_hold():
    diffs = differences(collect(), json.loads(PIN_FILE.read_text()))
    assert not diffs, "\n".join(diffs[:20])
