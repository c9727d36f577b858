"""The orientation model goes where the bead chain goes: in every kind of shipped field, for the
passive swimmer and for a fixed action sequence, its centre after 200 beats lies within 2 % of the
distance the chain travelled from the chain's own centre; and the passive benchmark on it gives the
chain's Omega1. The chain runs at the calibration's resolution (CALIBRATION_STEPS per beat), the
converged chain the tables were measured on: the environments' default 128 steps per beat differ
from it by about 0.5 % in Omega1 (docs/numerics.md)."""
import math

import numpy as np
import pytest

from viscogym.envs.passive import run_passive
from viscogym.simulation import load_scene
from viscogym.simulation.orientation import make_swimmers
from viscogym.analysis.calibration import CALIBRATION_STEPS

BEATS = 200
TOLERANCE = 0.02

FIELDS = {
    "uniform": ("viscotaxis", {"field.kind": "uniform"}),
    "comoving": ("viscotaxis", {"field.kind": "comoving", "field.alpha": 0.4}),
    "linear": ("viscotaxis", {}),
    "exponential, turning": ("viscotaxis", {"field.kind": "exponential", "field.alpha": 0.1,
                                            "field.rotation_rate": 0.01}),
    "exponential": ("viscotaxis", {"field.kind": "exponential", "field.alpha": 0.1}),
    "grid": ("viscotaxis-landscape", {}),
}


def c0_sequence(beat: int) -> np.ndarray:
    """C0 L of the four swimmers at ``beat``: passive, and a slow sweep of +-0.2, twice."""
    sweep = 0.2 * math.sin(2.0 * math.pi * beat / 50.0)
    return np.array([0.0, sweep, 0.0, sweep])


def path(scene_name: str, overrides: dict, model: str) -> np.ndarray:
    """Centres (BEATS, 4, 2) at each beat's end of four swimmers: start angles 0.3 (up the gradient)
    and -1.3 (down it, into the linear field's floor), passive and with the C0 sweep."""
    scene = load_scene(scene_name, {**overrides, "model.kind": model,
                                    "integrator.steps_per_beat": CALIBRATION_STEPS})
    sw = make_swimmers(scene, 4)
    sw.reset(np.array([0.3, 0.3, -1.3, -1.3]), np.zeros((4, 2)))
    if scene.field.kind == "grid":
        sw.set_landscape(np.arange(4), [11] * 4)
    out = np.empty((BEATS, 4, 2))
    for k in range(BEATS):
        sw.c0[:] = c0_sequence(k)
        out[k] = sw.advance(1).com[:, -1]
    return out


@pytest.mark.slow
@pytest.mark.parametrize("field", list(FIELDS))
def test_spp_centre_within_2_percent_of_the_chain(field):
    scene_name, overrides = FIELDS[field]
    chain = path(scene_name, overrides, "bead-chain")
    spp = path(scene_name, overrides, "spp")
    steps = np.diff(np.concatenate([np.zeros((1, 4, 2)), chain]), axis=0)
    travelled = np.hypot(steps[..., 0], steps[..., 1]).sum(axis=0)
    assert np.all(travelled > 15.0)                      # the comparison means something
    miss = np.hypot(*(spp[-1] - chain[-1]).T)
    assert np.all(miss <= TOLERANCE * travelled), f"{field}: miss {miss} of {travelled} travelled"


@pytest.mark.slow
def test_passive_benchmark_on_spp_gives_the_chains_omega1():
    """Omega1 fitted from the environment's observations alone, on the chain and on the SPP of the
    same flagellum (N = 50, the paper's comoving gradient, the benchmark's defaults): within 1 %."""
    chain = run_passive(steps_per_beat=CALIBRATION_STEPS)
    spp = run_passive(model="spp")
    assert spp["omega1"] == pytest.approx(chain["omega1"], rel=0.01)


def test_the_accuracy_bench_compares_the_two_models_in_every_shipped_field():
    """``viscogym bench spp --accuracy`` at a small size: every shipped id's field, the same seeded
    swimmers on both models; over 30 beats the SPP's centre stays within 2 % of the distance."""
    from viscogym.bench.orientation import ACCURACY_FIELDS, accuracy

    rows = accuracy(num=4, beats=30)
    assert [r["field"] for r in rows] == list(ACCURACY_FIELDS)
    for r in rows:
        assert r["swimmers"] == 4 and 0.0 <= r["median"] <= r["p95"] <= r["max"]
        assert r["max"] <= TOLERANCE, r
