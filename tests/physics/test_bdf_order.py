"""The implicit integrator's order in dt: started on a smooth stretch of the beat with the exact
history of a much finer run, BDF2's error over a quarter beat falls 4x and BDF3's 8x per halving
of dt (the truncation-error law of a k-th order multistep method)."""
from __future__ import annotations

import numpy as np
import pytest

from viscogym.simulation.scene import load_scene
from viscogym.simulation.swimmers import Swimmers

FINE = 1536          # steps per beat of the reference run (BDF3)
START = 2.0          # tau: the coarse runs start here, past the start-up of the beat
SPAN = 0.25          # tau: and run this long


def _scene(order, steps):
    return load_scene("paper-symmetric", {"flagellum.beads": 20, "integrator.kind": "implicit",
                                          "integrator.order": order, "integrator.steps_per_beat": steps,
                                          "run.samples_per_beat": 4})


def _fine_path():
    """Positions of the fine run at every fine step from START - 4/32 tau to START + SPAN."""
    sw = Swimmers(_scene(3, FINE))
    first = round((START - 4 / 32) * FINE)
    sw._call(1, first)
    path = {first: sw.pos[0].copy()}
    for k in range(first + 1, round((START + SPAN) * FINE) + 1):
        sw._call(1, 1)
        path[k] = sw.pos[0].copy()
    assert sw.substeps[0] == 0
    return path


@pytest.fixture(scope="module")
def fine_path():
    return _fine_path()


def _error(order, steps, path):
    """Largest bead distance (L) from the fine run after SPAN, started at START from the fine run's
    positions at START, START - dt, ..., START - 4 dt (the history the coarse BDF and its first
    guess expect)."""
    sw = Swimmers(_scene(order, steps))
    m = FINE // steps                     # fine steps per coarse step
    k0 = round(START * FINE)
    r0, r1, r2, r3, r4 = (path[k0 - j * m] for j in range(5))
    dt = 1.0 / steps
    sw.pos[0], sw.vel[0], sw.vel_prev[0] = r0, (r0 - r1) / dt, (r1 - r2) / dt
    sw.vel_prev2[0], sw.vel_prev3[0] = (r2 - r3) / dt, (r3 - r4) / dt
    sw.t[0] = START
    sw._call(1, round(SPAN * steps))
    assert sw.substeps[0] == 0 and sw.t[0] == pytest.approx(START + SPAN)
    return float(np.abs(sw.pos[0] - path[round((START + SPAN) * FINE)]).max())


@pytest.mark.parametrize("order", [2, 3])
def test_error_falls_as_dt_to_the_order(order, fine_path):
    errs = [_error(order, s, fine_path) for s in (32, 64, 128)]
    ratios = [a / b for a, b in zip(errs, errs[1:])]
    observed = np.log2(ratios)   # measured: BDF2 1.61, 1.79; BDF3 2.80, 2.94 (nearer the order as dt falls)
    assert abs(observed[0] - order) < 0.5 and abs(observed[1] - order) < 0.3, (errs, observed)
