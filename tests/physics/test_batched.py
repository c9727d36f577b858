"""The batched implicit kernel (viscogym.physics.batched, SIMD lanes) against today's per-swimmer
kernel (viscogym.physics.implicit): the same results BIT FOR BIT (positions, velocity history,
times, samples, health counters and the noise streams) over 10 beats, in every field kind, with
noise, per-swimmer C0, masks, ragged batches, the substep fallback and a failing swimmer, on 1 and
2 threads."""
from __future__ import annotations

import math

import numba
import numpy as np
import pytest

from viscogym.physics.batched import LANES, SCALAR_BELOW
from viscogym.physics.sampling import NEWTON_FAILED, OK
from viscogym.simulation import Swimmers, load_scene

FIELDS = {
    "uniform": {"field.kind": "uniform"},
    "comoving": {"field.kind": "comoving", "field.alpha": 0.4},
    "linear, rotating": {"field.kind": "linear", "field.alpha": 0.4, "field.rotation_rate": 0.3},
    "exponential": {"field.kind": "exponential", "field.alpha": 0.3},
    "grid (patches)": {"field.kind": "grid", "field.generator": "patches"},
}
ARRAYS = Swimmers.STATE + Swimmers.COUNTERS


def _swimmers(kernel, over, batch, setup=None):
    scene = load_scene("paper-symmetric", {"flagellum.beads": 16, "integrator.kind": "implicit",
                                           "run.samples_per_beat": 8, **over})
    sw = Swimmers(scene, batch=batch, kernel=kernel)
    sw.c0[:] = np.linspace(-1.5, 1.5, batch)     # per swimmer; |b C| > 0.4 takes the libm branch
    sw.set_direction(np.arange(batch), np.linspace(0.3, 2.0, batch))
    if setup is not None:
        setup(sw)
    return sw


def _run(kernel, over, batch=3, beats=10, setup=None, mask=None):
    sw = _swimmers(kernel, over, batch, setup)
    samples = sw.advance(beats, raise_on_divergence=False, warn_substeps=False, mask=mask)
    return sw, samples


def assert_identical(a, b):
    (sa, ra), (sb, rb) = a, b
    for name in ARRAYS:
        np.testing.assert_array_equal(getattr(sa, name), getattr(sb, name), err_msg=name, strict=True)
    np.testing.assert_array_equal(ra.theta, rb.theta, strict=True)
    np.testing.assert_array_equal(ra.com, rb.com, strict=True)


def _both(over, **kw):
    per = _run("per-swimmer", over, **kw)
    bat = _run("batched", over, **kw)
    assert_identical(per, bat)
    return per, bat


def test_the_batched_kernel_is_the_default_and_todays_stays_selectable():
    scene = load_scene("paper-symmetric", {"flagellum.beads": 8, "integrator.kind": "implicit"})
    assert Swimmers(scene).kernel == "batched"
    assert Swimmers(scene, kernel="per-swimmer").kernel == "per-swimmer"
    with pytest.raises(ValueError, match="kernel"):
        Swimmers(scene, kernel="vectorised")
    assert LANES >= 3 > SCALAR_BELOW   # the tests below with batch 3 run the lanes


@pytest.mark.parametrize("name", list(FIELDS))
def test_every_field_kind_bit_for_bit_over_ten_beats(name):
    (sw, _), _ = _both(FIELDS[name])
    assert np.all(sw.status == OK) and sw.t[0] == pytest.approx(10.0)
    assert np.ptp(sw.pos[:, :, 0].mean(axis=1)) > 0.0    # the swimmers did differ


def test_grid_fields_of_their_own_per_swimmer():
    _both(FIELDS["grid (patches)"], setup=lambda sw: sw.set_landscape(np.arange(sw.batch), [5, 6, 7]))


@pytest.mark.parametrize("batch", [1, 3, 17])
def test_batches_that_are_not_a_multiple_of_the_lanes(batch):
    _both(FIELDS["comoving"], batch=batch, beats=4)


@pytest.mark.parametrize("batch", [1, 3, 11])
def test_bdf3_bit_for_bit_with_noise(batch):
    """BDF3 (its own predictor and stopping test) in a chunk of lanes and, at batch 1 and in the
    remainder of 11, in the batched kernel's per-swimmer code."""
    _both({**FIELDS["linear, rotating"], "integrator.order": 3, "noise.rotational_diffusion": 0.5,
           "noise.seed": 3}, batch=batch, beats=4)


@pytest.mark.parametrize("order", [2, 3])
def test_long_chains_bit_for_bit(order):
    """N = 60: loops over rows this long are where LLVM would vectorise across rows (from N = 44 in
    one measured build), so their code differs from the short chains' of the other tests."""
    _both({**FIELDS["linear, rotating"], "flagellum.beads": 60, "integrator.order": order,
           "noise.rotational_diffusion": 0.5, "noise.seed": 5}, batch=9, beats=2)


def test_rotational_noise_draws_the_same_streams():
    (sw, _), _ = _both({**FIELDS["comoving"], "noise.rotational_diffusion": 0.5, "noise.seed": 11})
    assert np.all(sw.rng != _swimmers("batched", FIELDS["comoving"], 3).rng)   # the streams advanced


def test_skipped_swimmers_are_left_alone():
    mask = np.array([True, False, True, True, False])
    (sw, rec), _ = _both(FIELDS["linear, rotating"], batch=5, beats=3, mask=mask)
    fresh = _swimmers("batched", FIELDS["linear, rotating"], 5)
    np.testing.assert_array_equal(sw.pos[~mask], fresh.pos[~mask])
    assert np.all(sw.t[~mask] == 0.0) and np.all(np.isnan(rec.theta[~mask]))


def test_the_substep_fallback_lane_by_lane():
    """Eight coarse steps per beat at high amplitude and Sp^4: some steps are retaken as
    backward-Euler substeps (by the scalar code, in their lane), the others stay BDF2."""
    over = {**FIELDS["comoving"], "integrator.steps_per_beat": 8, "flagellum.amplitude": 12.0,
            "flagellum.sp4": 1000.0}
    (sw, _), _ = _both(over, beats=3)
    assert np.all(sw.substeps > 0) and np.all(sw.status == OK)


def test_a_failed_first_guess_is_retaken_in_its_lane_only():
    def nan_guess(sw):
        sw.advance(1, warn_substeps=False)   # past the start steps, which do not read vel_prev
        sw.vel_prev[1] = np.nan       # Newton's first guess of swimmer 1 is NaN: one fallback
    (sw, _), _ = _both({**FIELDS["comoving"], "integrator.order": 2}, beats=2, setup=nan_guess)   # BDF2's guess
    assert sw.substeps[1] == 2 and sw.substeps[0] == sw.substeps[2] == 0
    assert np.all(sw.status == OK)


def test_one_swimmer_fails_while_the_others_continue():
    def poison(sw):
        sw.c0[1] = np.nan             # every step and substep of swimmer 1 fails (a NaN position is refused
                                      # before any step: sampling.may_advance)
    (sw, rec), _ = _both(FIELDS["comoving"], beats=3, setup=poison)
    assert sw.status[1] == NEWTON_FAILED and sw.t[1] == 0.0 and sw.substeps[1] == 64
    assert np.all(sw.status[[0, 2]] == OK) and np.all(sw.t[[0, 2]] == pytest.approx(3.0))
    assert np.all(np.isfinite(rec.theta[[0, 2]])) and np.all(np.isnan(rec.theta[1]))


def test_one_and_two_threads_give_the_same_bits():
    if numba.config.NUMBA_NUM_THREADS < 2:
        pytest.skip("one thread only")
    over = {**FIELDS["comoving"], "noise.rotational_diffusion": 0.2}
    threads = numba.get_num_threads()
    runs = []
    try:
        for t in (1, 2):
            numba.set_num_threads(t)
            runs.append(_run("batched", over, batch=2 * LANES + 3, beats=3))
    finally:
        numba.set_num_threads(threads)
    assert_identical(*runs)


def test_results_continue_across_calls_bit_for_bit():
    """Times are whole steps however a run is split: two calls of 2 beats equal one of 4, and a
    swimmer reset in between (its own step count) is stepped in the same chunk as the others."""
    runs = []
    for kernel in ("per-swimmer", "batched"):
        sw = _swimmers(kernel, FIELDS["comoving"], 4)
        sw.advance(2, warn_substeps=False)
        sw.reset([0.5], [[1.0, 2.0]], which=np.array([False, True, False, False]))
        samples = sw.advance(2, warn_substeps=False)
        runs.append((sw, samples))
    assert_identical(*runs)
    assert runs[1][0].t[1] == pytest.approx(2.0) and runs[1][0].t[0] == pytest.approx(4.0)
    assert math.isfinite(runs[1][1].theta[1, -1])


def _small_grid(boundary):
    """A 6 x 6 grid of spacing 0.3 L (1.8 L across): the swimmer crosses its edges, wrapped
    (periodic) or beyond them (clamped, the edge values)."""
    return {"field.kind": "grid", "field.generator": "random", "field.nodes": 6, "field.spacing": 0.3,
            "field.correlation_length": 0.6, "field.contrast": 1.0, "field.boundary": boundary}


@pytest.mark.parametrize("boundary", ["periodic", "clamp"])
def test_grid_fields_across_the_edge_bit_for_bit(boundary):
    (sw, _), _ = _both(_small_grid(boundary), batch=5, beats=4,
                       setup=lambda sw: sw.set_landscape(np.arange(sw.batch), np.arange(sw.batch) + 3))
    assert np.all(sw.status == OK)


def test_grid_lanes_with_periodic_and_clamped_swimmers_mixed():
    def mixed(sw):
        sw.set_landscape(np.arange(sw.batch), [1, 2, 3, 4, 5])
        sw.field.params["periodic"] = [1, 0, 1, 0, 0]
    _both(_small_grid("periodic"), batch=5, beats=4, setup=mixed)


def test_the_lane_interpolation_is_the_scalar_one_at_awkward_points():
    """batched._grid_viscosity_lanes against fields.fill_viscosity (bicubic, exp) bit for bit: on
    nodes, on cell edges, just below 0 and below a period, far outside, at NaN and inf, in lanes
    with different grids, boundary rules and origins."""
    from viscogym.physics.batched import (
        B0,
        BEAD,
        FETA,
        FR,
        RR,
        W,
        _grid_viscosity_lanes,
        new_buffer,
    )
    from viscogym.physics.fields import fill_viscosity
    from viscogym.physics.params import FIELD_DTYPE, FIELD_KINDS, Field

    rng = np.random.default_rng(5)
    grids = rng.normal(size=(3, 5, 7))
    params = np.zeros(W, dtype=FIELD_DTYPE)
    params["grid"] = np.arange(W) % 3
    params["periodic"] = np.arange(W) % 2
    params["h"] = [0.5, 0.25, 1.0, 0.3, 0.5, 0.7, 2.0, 0.1]
    params["x0"] = rng.uniform(-2.0, 2.0, W)
    params["y0"] = rng.uniform(-2.0, 2.0, W)
    field = Field(FIELD_KINDS["grid"], params, grids)
    tiny = np.nextafter(0.0, -1.0)
    special = [(0.0, 0.0), (tiny, tiny), (-1e-17, 3.0), (7.0, 5.0), (6.0, 4.0), (7.0 - 1e-16, 5.0 - 1e-16),
               (-7.0 - 1e-15, -5.0 - 1e-15), (-7.0, -5.0), (3.5, 2.0), (1e6, -1e6), (-30.25, 17.5), (2.0, 3.0),
               (np.nan, 0.0), (0.0, np.inf), (-np.inf, 1.0), (0.5, -0.0), (-0.0, -0.0)]
    n = len(special) + 40
    for _ in range(3):
        buf = new_buffer(n)
        pos = np.empty((W, n, 2))
        for l in range(W):
            p = params[l]
            g = np.array(special + list(rng.uniform(-12.0, 12.0, (40, 2))))   # grid coordinates
            pos[l, :, 0] = p["x0"] + g[:, 0] * p["h"]
            pos[l, :, 1] = p["y0"] + g[:, 1] * p["h"]
            rng.shuffle(pos[l])
            for i in range(n):
                buf[B0 + i * BEAD + FR * W + l] = pos[l, i, 0]
                buf[B0 + i * BEAD + RR + FR * W + l] = pos[l, i, 1]
        _grid_viscosity_lanes(n, field, np.arange(W), buf)
        for l in range(W):
            want = np.empty(n)
            fill_viscosity(field.kind, params[l], grids[params[l]["grid"]], 0.0, pos[l], want)
            got = np.array([buf[B0 + i * BEAD + FETA * W + l] for i in range(n)])
            np.testing.assert_array_equal(got, want, strict=True)
            assert np.isnan(got).sum() == 3
