"""The batch state Swimmers: start geometry, determinism, chunk independence, masks, the field it
owns (direction per swimmer, ln eta anywhere), the beat summary and the shape snapshots, each
against what docs/conventions.md and docs/numerics.md say, written out in the test."""
from __future__ import annotations

import math

import numpy as np
import pytest

from viscogym.simulation.scene import load_scene
from viscogym.simulation.swimmers import Swimmers


def small_scene(**over):
    base = {"flagellum.beads": 20, "integrator.kind": "implicit", "run.beats": 3, "run.transient": 1,
            "run.samples_per_beat": 16}
    return load_scene("paper-symmetric", {**base, **over})


def test_reset_places_straight_rods():
    """A straight rod of N beads at rest length b, polarity P = r_0 - r_{N-1} at angle theta (bead 0
    ahead), centre of mass (x, y), at rest, t = 0, C0 from the scene."""
    sw = Swimmers(small_scene(**{"flagellum.c0": -0.3}), 3)
    thetas = np.array([0.0, 2.0, 7.0])                    # 7 rad: the angle is kept unwrapped
    xy = np.array([[0.0, 0.0], [1.5, -2.0], [-3.0, 4.0]])
    sw.reset(thetas, xy)
    b = 1.0 / 19
    for i in range(3):
        p = sw.pos[i]
        np.testing.assert_allclose(np.linalg.norm(np.diff(p, axis=0), axis=1), b, rtol=1e-12)
        pol = p[0] - p[-1]
        np.testing.assert_allclose(pol / np.linalg.norm(pol), [math.cos(thetas[i]), math.sin(thetas[i])], atol=1e-12)
        np.testing.assert_allclose(p.mean(axis=0), xy[i], atol=1e-12)
    assert not sw.vel.any() and not sw.vel_prev.any() and not sw.t.any()
    np.testing.assert_array_equal(sw.theta, thetas)
    np.testing.assert_array_equal(sw.c0, -0.3)
    s = sw.advance(1)
    assert np.all(np.abs(s.theta[2] - 7.0) < 0.5)         # unwrapped: near 7, not near 7 - 2 pi
    # a partial reset leaves the others alone
    before = sw.pos[[0, 2]].copy()
    sw.reset(np.array([1.0]), np.array([[9.0, 9.0]]), which=np.array([1]))
    np.testing.assert_array_equal(sw.pos[[0, 2]], before)
    np.testing.assert_allclose(sw.pos[1].mean(axis=0), [9.0, 9.0], atol=1e-12)
    assert sw.t[1] == 0.0 and sw.t[0] == 1.0


def test_same_scene_twice_is_bit_identical():
    scene = small_scene()
    runs = []
    for _ in range(2):
        sw = Swimmers(scene, 3)
        sw.reset(np.array([0.0, 1.0, -2.0]), np.array([[0.0, 0.0], [1.0, -1.0], [5.0, 3.0]]))
        s = sw.advance(3, 16)
        runs.append((s.t, s.theta, s.com, sw.pos.copy(), sw.vel.copy()))
    for a, b in zip(*runs):
        assert np.array_equal(a, b)


def _one_and_four(scene):
    one, four = Swimmers(scene), Swimmers(scene)
    s1 = one.advance(4)
    parts = [four.advance(1) for _ in range(4)]
    theta = np.concatenate([p.theta for p in parts], axis=1)
    t = np.concatenate([p.t for p in parts])
    return one, four, s1, theta, t


def test_chunked_runs_agree():
    """docs/numerics.md: one call of 4 beats or four calls of one give the same run, bit for bit with
    implicit (its whole state is carried; at the default 128 steps per beat), to round-off with
    verlet (the merged friction step between two steps becomes two half steps at a call boundary)."""
    one, four, s1, theta, t = _one_and_four(small_scene(**{"run.samples_per_beat": 4}))
    np.testing.assert_array_equal(t, s1.t)
    assert np.array_equal(theta, s1.theta) and np.array_equal(one.pos, four.pos)
    assert np.array_equal(one.vel, four.vel) and np.array_equal(one.vel_prev, four.vel_prev)
    one, four, s1, theta, t = _one_and_four(small_scene(**{"integrator.kind": "verlet", "flagellum.beads": 10,
                                                           "run.samples_per_beat": 4}))
    np.testing.assert_allclose(t, s1.t, rtol=0, atol=1e-13)
    np.testing.assert_allclose(theta, s1.theta, rtol=0, atol=1e-10)
    np.testing.assert_allclose(four.pos, one.pos, rtol=0, atol=1e-10)


def test_chunked_implicit_runs_bit_identical_at_any_steps_per_beat():
    """Step times are whole steps since the reset, (k + 1) dt, however the run is split into calls."""
    one, four, s1, theta, _ = _one_and_four(small_scene(**{"run.samples_per_beat": 4,
                                                           "integrator.steps_per_beat": 96}))
    np.testing.assert_allclose(four.pos, one.pos, rtol=0, atol=1e-13)    # it does agree to round-off
    assert np.array_equal(theta, s1.theta) and np.array_equal(one.pos, four.pos)


def test_samples_fall_on_steps_and_times():
    sw = Swimmers(small_scene(**{"integrator.steps_per_beat": 100}))   # rounded up to 112 = 7 x 16
    assert sw.steps_per_beat == 112
    s = sw.advance(2)
    np.testing.assert_allclose(s.t, (np.arange(32) + 1) / 16, rtol=0, atol=1e-15)
    assert s.theta.shape == (1, 32) and s.com.shape == (1, 32, 2) and s.samples_per_beat == 16
    assert sw.t[0] == pytest.approx(2.0, abs=1e-12)
    with pytest.raises(ValueError, match="must divide"):
        sw.advance(1, samples_per_beat=15)


def test_mask_steps_only_the_chosen_swimmers():
    sw = Swimmers(small_scene(), 3)
    sw.advance(1)
    frozen = sw.pos[1].copy()
    s = sw.advance(1, mask=np.array([True, False, True]))
    np.testing.assert_array_equal(sw.pos[1], frozen)
    assert np.isnan(s.theta[1]).all() and np.isfinite(s.theta[[0, 2]]).all()
    assert sw.t.tolist() == [2.0, 1.0, 2.0] and sw.status.tolist() == [0, 0, 0]
    # the swimmers that did step are those of an unmasked run
    ref = Swimmers(small_scene(), 3)
    ref.advance(2)
    np.testing.assert_array_equal(sw.pos[[0, 2]], ref.pos[[0, 2]])


def test_direction_per_swimmer_and_log_viscosity():
    """A linear field, ln eta = ln max(floor, 1 + alpha r . d), d per swimmer (set_direction)."""
    alpha, floor = 0.5, 0.05
    sw = Swimmers(small_scene(**{"field.kind": "linear", "field.alpha": alpha, "field.floor": floor}), 3)
    angles = np.array([0.3, -2.0, math.pi])
    sw.set_direction(np.arange(3), angles)
    pts = np.array([[0.5, 1.0], [2.0, -0.5], [4.0, 3.0]])
    got = sw.log_viscosity(pts)                       # point j in the field of swimmer j
    want = [math.log(max(floor, 1 + alpha * (x * math.cos(a) + y * math.sin(a)))) for (x, y), a in zip(pts, angles)]
    np.testing.assert_allclose(got, want, rtol=1e-13)
    got = sw.log_viscosity(pts, idx=[1, 1, 1])
    want = [math.log(max(floor, 1 + alpha * (x * math.cos(-2.0) + y * math.sin(-2.0)))) for x, y in pts]
    np.testing.assert_allclose(got, want, rtol=1e-13)
    sw.set_direction([2], [math.pi / 2])
    assert sw.field.params["dx"][2] == pytest.approx(0.0, abs=1e-16) and sw.field.params["dy"][2] == 1.0
    assert sw.field.params["dx"][0] == pytest.approx(math.cos(0.3))


def test_comoving_log_viscosity_is_zero_at_the_centre_and_the_grid_is_relative():
    sw = Swimmers(small_scene(**{"field.kind": "comoving", "field.alpha": 0.4}), 1)
    assert sw.log_viscosity(np.array([[3.0, -7.0]]))[0] == 0.0
    xs, ys = np.array([-0.5, 0.0, 0.5]), np.array([1.0, 2.0])
    grid = sw.log_viscosity_grid(0, xs, ys, centre=(0.0, 1.5))
    want = np.log(1 + 0.4 * (ys[:, None] - 1.5) + 0 * xs[None, :])        # gradient along +y
    np.testing.assert_allclose(grid, want, rtol=1e-13)


def test_beat_summary_against_the_samples():
    """Per swimmer: the mean of the beat's sampled theta, its cos and sin, the last centre of mass,
    ln eta there (exponential field: alpha r . d exactly), ok."""
    alpha = 0.7
    sw = Swimmers(small_scene(**{"field.kind": "exponential", "field.alpha": alpha, "field.direction": 0.5}), 3)
    sw.reset(np.array([0.0, 1.0, 2.0]), np.array([[0.0, 0.0], [2.0, 1.0], [-1.0, 3.0]]))
    s = sw.advance(1)
    summ = sw.beat_summary(s, np.array([2, 0]))
    for j, i in enumerate((2, 0)):
        th = s.theta[i].mean()
        assert summ["theta"][j] == pytest.approx(th, abs=1e-14)
        assert summ["cos"][j] == pytest.approx(math.cos(th), abs=1e-14)
        assert summ["sin"][j] == pytest.approx(math.sin(th), abs=1e-14)
        x, y = s.com[i, -1]
        assert (summ["x"][j], summ["y"][j]) == (x, y)
        np.testing.assert_allclose(s.com[i, -1], sw.pos[i].mean(axis=0), atol=1e-14)
        assert summ["log_eta"][j] == pytest.approx(alpha * (x * math.cos(0.5) + y * math.sin(0.5)), rel=1e-13)
        assert summ["ok"][j]


def test_shapes_record_the_next_beat():
    sw = Swimmers(small_scene(), 2)
    sw.advance(1)
    start = sw.pos.copy()
    shapes = sw.shapes(8)
    assert shapes.shape == (8, 2, 20, 2)
    np.testing.assert_array_equal(shapes[0], start)
    assert sw.t.tolist() == pytest.approx([2.0, 2.0])
    # snapshot k is the state at t = 1 + k / 8: every other one of 8 is one of 4 (implicit: bit for bit)
    ref = Swimmers(small_scene(), 2)
    ref.advance(1)
    np.testing.assert_array_equal(ref.shapes(4), shapes[::2])
