"""Grid fields in the simulation: the bead chain in a grid that holds a known field moves as in that
field; the generators against their definitions (a random field's standard deviation and
correlation function, the patches' local maxima, the peak's place); files and their refusals;
per-swimmer landscapes, bit for bit."""
from __future__ import annotations

import math

import numpy as np
import pytest

from viscogym.simulation import Swimmers, load_scene, validate_scene
from viscogym.simulation.landscapes import generate, grid_origin
from viscogym.simulation.scene import SceneError

BASE = {"flagellum": {"beads": 16}, "run": {"beats": 6, "samples_per_beat": 16}, "integrator": {"order": 2}}


def scene(**field):
    return validate_scene({**BASE, "field": field})


def test_a_grid_holding_the_exponential_field_moves_the_swimmer_as_that_field():
    """ln eta of the exponential field is linear, which the grid reproduces exactly: a swimmer
    started across the gradient turns and climbs along the same path, to round-off."""
    alpha = 0.8
    expo = Swimmers(scene(kind="exponential", alpha=alpha, direction=math.pi / 2))
    grid = Swimmers(scene(kind="grid", nodes=64, spacing=0.5, correlation_length=3.0))
    f = grid.field
    y = f.params[0]["y0"] + f.params[0]["h"] * np.arange(64)
    f.grids[0] = (alpha * y)[:, None] * np.ones(64)
    a, b = expo.advance(6), grid.advance(6)
    assert np.abs(a.com[0, -1]).max() > 0.5            # it swam
    np.testing.assert_allclose(b.com, a.com, rtol=0, atol=1e-9)
    np.testing.assert_allclose(b.theta, a.theta, rtol=0, atol=1e-9)
    np.testing.assert_allclose(grid.log_viscosity(b.com[:, -1]), alpha * b.com[0, -1, 1], atol=1e-12)


def test_the_same_seed_gives_the_same_landscape_bit_for_bit():
    for gen in ("patches", "random", "peak"):
        field = scene(kind="grid", generator=gen, seed=5).field
        a, b = generate(field), generate(field)
        assert np.array_equal(a, b)
        assert not np.array_equal(a, generate(field, seed=6))
        centre = (field.nodes - 1) // 2
        assert a[centre, centre] == 0.0                 # eta0 at the start


def test_the_random_field_has_its_standard_deviation_and_correlation_length():
    """Gaussian correlation exp(-r^2 / (2 l^2)): at lag l the correlation is exp(-1/2) = 0.607
    (statistical error about 0.01 over 4 fields of (256 h / l)^2 = 4096 correlation areas each)."""
    field = scene(kind="grid", generator="random", nodes=256, spacing=0.5, correlation_length=2.0,
                  contrast=0.7, boundary="periodic").field
    lag = 4                                            # 4 h = l
    corr = []
    for seed in range(4):
        z = generate(field, seed)
        assert z.std() == pytest.approx(0.7, rel=1e-12)
        z = z - z.mean()
        corr.append(np.mean(z * np.roll(z, lag, axis=1)) / z.var())
        corr.append(np.mean(z * np.roll(z, lag, axis=0)) / z.var())
    assert np.mean(corr) == pytest.approx(math.exp(-0.5), abs=0.04)


def _local_maxima(z):
    inner = z[1:-1, 1:-1]
    neighbours = [z[1 + dj:z.shape[0] - 1 + dj, 1 + di:z.shape[1] - 1 + di]
                  for dj in (-1, 0, 1) for di in (-1, 0, 1) if dj or di]
    return int(np.sum(np.all([inner > n for n in neighbours], axis=0)))


def test_patches_have_several_local_maxima_and_the_peak_one():
    patches = scene(kind="grid", generator="patches", patches=8).field
    counts = [_local_maxima(generate(patches, s)) for s in range(10)]
    assert min(counts) >= 2 and max(counts) <= 8
    peak = scene(kind="grid", generator="peak", contrast=2.0, correlation_length=3.0).field
    for s in range(10):
        z = generate(peak, s)
        assert _local_maxima(z) == 1
        j, m = np.unravel_index(np.argmax(z), z.shape)
        x0, y0 = grid_origin(z.shape, peak.spacing)
        r = math.hypot(x0 + m * peak.spacing, y0 + j * peak.spacing)
        width = peak.nodes * peak.spacing
        assert 0.2 * width - peak.spacing <= r <= 0.4 * width + peak.spacing
        assert z.max() - z.min() == pytest.approx(2.0, rel=0.02)


def test_a_grid_file_is_read_relative_to_its_scene(tmp_path):
    eta = np.exp(np.random.default_rng(0).normal(scale=0.3, size=(20, 30)))
    np.save(tmp_path / "eta.npy", eta)
    (tmp_path / "s.toml").write_text('[field]\nkind = "grid"\ngrid_file = "eta.npy"\nspacing = 0.25\n')
    sw = Swimmers(load_scene(tmp_path / "s.toml"))
    np.testing.assert_allclose(sw.field.grids[0], np.log(eta), rtol=1e-15)
    x0, y0 = grid_origin((20, 30), 0.25)
    p = sw.field.params[0]
    assert (p["x0"], p["y0"], p["h"]) == (x0, y0, 0.25)
    assert sw.log_viscosity(np.array([[x0 + 3 * 0.25, y0 + 5 * 0.25]]))[0] == pytest.approx(math.log(eta[5, 3]))


@pytest.mark.bad_input(
    'a grid file that is missing, unreadable, a pickle, not 2-D, smaller than 4 or larger than 2048 '
    'nodes per side, with a value <= 0 or non-finite, or beyond |ln eta| = 15',
    '`field.grid_file`',
    '`SceneError` naming `field.grid_file` and what is allowed; a pickled array is never unpickled',
    section='scenes',
    also=('tests/simulation/test_grid_fields.py::test_missing_file_and_bad_keys_are_refused',))
@pytest.mark.parametrize("content, message", [
    (np.array([{"a": 1}], dtype=object), "not a .npy array"),      # a pickle: never loaded
    (np.ones(10), "2-D"),
    (np.ones((3, 50)), "4 .."),
    (-np.ones((8, 8)), "> 0"),
    (np.full((8, 8), 1e9), "allowed: <= 15"),
])
def test_bad_grid_files_are_refused_in_one_line(tmp_path, content, message):
    np.save(tmp_path / "bad.npy", content, allow_pickle=True)
    (tmp_path / "s.toml").write_text('[field]\nkind = "grid"\ngrid_file = "bad.npy"\n')
    with pytest.raises(SceneError, match=message) as err:
        Swimmers(load_scene(tmp_path / "s.toml"))
    assert "field.grid_file" in str(err.value) and "\n" not in str(err.value)


@pytest.mark.bad_input(
    'a grid too coarse for its features',
    '`field.correlation_length` < 2 `field.spacing`',
    '`SceneError` with the smallest allowed length',
    section='scenes')
def test_missing_file_and_bad_keys_are_refused(tmp_path):
    (tmp_path / "s.toml").write_text('[field]\nkind = "grid"\ngrid_file = "nope.npy"\n')
    with pytest.raises(SceneError, match="field.grid_file.*cannot be read"):
        Swimmers(load_scene(tmp_path / "s.toml"))
    with pytest.raises(SceneError, match="field.rotation_rate = 0.1: a grid field has no gradient"):
        scene(kind="grid", rotation_rate=0.1)
    with pytest.raises(SceneError, match="field.correlation_length = 0.5.*allowed: >= 2 x spacing"):
        scene(kind="grid", correlation_length=0.5, spacing=0.5)


@pytest.mark.bad_input(
    'a turning uniform or grid field; a landscape per episode without a generated grid; a top region '
    'without a grid',
    '`field.rotation_rate`, `env.random_landscape`, `env.top_region`',
    '`SceneError` naming the key and what it needs',
    section='scenes',
    also=('tests/simulation/test_grid_fields.py::test_missing_file_and_bad_keys_are_refused',))
@pytest.mark.parametrize("override, words", [
    ({"field.kind": "uniform", "field.rotation_rate": 0.1}, ["field.rotation_rate = 0.1", "uniform field has no gradient"]),
    ({"env.random_landscape": True}, ["env.random_landscape = true", "field.kind = 'grid' with a generator"]),
    ({"env.random_landscape": True, "field.kind": "grid", "field.grid_file": "g.npy"}, ["no field.grid_file"]),
    ({"env.top_region": 0.1}, ["env.top_region = 0.1", "needs field.kind = 'grid'"]),
])
def test_keys_that_need_another_field_are_refused_in_one_line(override, words):
    """A turning field without a gradient, a landscape per episode without a generated grid and a
    top region without a grid: refused, one line naming the key and what it needs."""
    with pytest.raises(SceneError) as err:
        load_scene("viscotaxis", override)
    assert "\n" not in str(err.value)
    for word in words:
        assert word in str(err.value)


def test_per_swimmer_landscapes_equal_single_swimmers_bit_for_bit():
    """set_landscape gives each swimmer its own grid: swimmer i of a batch moves exactly as a
    single swimmer given the same seed."""
    sc = scene(kind="grid", generator="patches", contrast=1.5)
    seeds = [11, 12, 13]
    batch = Swimmers(sc, 3)
    batch.set_landscape(np.arange(3), seeds)
    assert batch.field.grids.shape[0] == 3 and list(batch.field.params["grid"]) == [0, 1, 2]
    got = batch.advance(3)
    for i, s in enumerate(seeds):
        one = Swimmers(sc, 1)
        one.set_landscape([0], [s])
        want = one.advance(3)
        assert np.array_equal(got.com[i], want.com[0]) and np.array_equal(got.theta[i], want.theta[0])
    assert not np.array_equal(got.com[0], got.com[1])
