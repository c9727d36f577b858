"""ViscotaxisLandscape-v0: a new seeded landscape per episode, the reward (the climb in ln eta plus
the bonus of the top region, which ends the episode) against its definition, rendering that shows
the landscape; and a turning gradient's direction in info."""
from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import viscogym  # noqa: F401  (registers the ids)

ID = "ViscotaxisLandscape-v0"


def _top(grid, fraction=0.1):
    return grid.max() - fraction * (grid.max() - grid.min())


def test_every_episode_has_its_own_landscape_and_the_seed_fixes_it():
    env = gym.make(ID, max_beats=3).unwrapped
    env.reset(seed=4)
    first = env.swimmers.field.grids[0].copy()
    env.reset()
    second = env.swimmers.field.grids[0].copy()
    env.reset(seed=4)
    assert np.array_equal(env.swimmers.field.grids[0], first)
    assert not np.array_equal(first, second)
    venv = gym.make_vec(ID, num_envs=3, max_beats=3)
    venv.reset(seed=4)
    assert np.array_equal(venv.engine.swimmers.field.grids[0], first)     # env i is seeded s + i
    assert not np.array_equal(venv.engine.swimmers.field.grids[1], first)


def test_the_return_is_the_climb_plus_the_bonus_and_the_top_ends_the_episode():
    """Started on the landscape's highest node, the first beat is in the top region: terminated,
    reward = ln eta(end) - ln eta(start of the beat) + 1. Elsewhere rewards telescope to the climb."""
    env = gym.make(ID).unwrapped
    env.reset(seed=9)
    sw = env.swimmers
    grid = sw.field.grids[0]
    p = sw.field.params[0]
    j, m = np.unravel_index(np.argmax(grid), grid.shape)
    peak = (p["x0"] + m * p["h"], p["y0"] + j * p["h"])
    obs, info = env.reset(seed=9, options={"position": peak})
    assert np.array_equal(sw.field.grids[0], grid)            # the same seed, the same landscape
    before = math.log(info["eta"])
    obs, reward, terminated, truncated, info = env.step(np.zeros(1, np.float32))
    after = math.log(info["eta"])
    assert after >= _top(grid) and terminated and not truncated
    assert reward == pytest.approx(after - before + 1.0, abs=1e-12)
    # from the origin: no bonus until the top, and the rewards sum to the climb
    obs, info = env.reset(seed=9)
    start, total = math.log(info["eta"]), 0.0
    for _ in range(40):
        obs, reward, terminated, truncated, info = env.step(np.array([0.5], np.float32))
        total += reward
        assert terminated == (math.log(info["eta"]) >= _top(grid))
        if terminated:
            break
    bonus = 1.0 if terminated else 0.0
    assert total == pytest.approx(math.log(info["eta"]) - start + bonus, abs=1e-10)
    assert obs[2] == pytest.approx(math.log(info["eta"]), abs=1e-6)


def test_rendering_shows_the_landscape():
    env = gym.make(ID, render_mode="rgb_array", render_size=128)
    env.reset(seed=2)
    frame = env.render()
    renderer = env.unwrapped._renderer
    assert renderer.view == pytest.approx(5 * 3.0) and renderer.span == pytest.approx(1.5)
    colours = np.unique(frame.reshape(-1, 3), axis=0)
    assert len(colours) > 30                                   # a field, not one colour
    # the warmest pixel lies where ln eta is highest in the view
    sw = env.unwrapped.swimmers
    centre = sw.pos[0].mean(axis=0)
    log_eta = sw.log_viscosity_grid(0, centre[0] + renderer.dx[0], centre[1] + renderer.dy[:, 0], centre)
    red = frame[..., 0].astype(float) - frame[..., 2]
    assert np.corrcoef(red.ravel(), log_eta.ravel())[0, 1] > 0.8


def test_a_turning_gradient_reports_its_present_direction():
    env = gym.make("Viscotaxis-v0", overrides={"field.rotation_rate": 0.05}, max_beats=5)
    obs, info = env.reset(seed=0, options={"direction": 0.4})
    assert info["direction"] == pytest.approx(0.4 + 0.05 * 1.0)            # after the warm-up beat
    for beat in range(1, 4):
        obs, r, te, tr, info = env.step(np.zeros(1, np.float32))
        assert info["direction"] == pytest.approx(0.4 + 0.05 * (beat + 1))
        phi = info["direction"]
        x, y = info["com"]
        assert info["eta"] == pytest.approx(math.exp(0.4 * (x * math.cos(phi) + y * math.sin(phi))), rel=1e-12)
