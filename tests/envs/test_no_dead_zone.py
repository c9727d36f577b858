"""No region of a task is information-free: in the gradient tasks every beat of a random policy
changes ln eta (no reward of exactly 0, as on the floor of 0.1.0's linear field), and no landscape
episode starts in or near its top region (which paid the bonus after one beat to any policy)."""
import math

import gymnasium as gym
import numpy as np
import pytest

from viscogym.envs.engine import START_TOP_DISTANCE, top_distance

GRADIENT_TASKS = ("Viscotaxis-v0", "ViscotaxisRandomGradient-v0", "ViscotaxisNoisy-v0", "ViscotaxisEgocentric-v0")


@pytest.mark.parametrize("env_id", GRADIENT_TASKS)
def test_a_random_policy_never_gets_a_flat_beat(env_id):
    num, beats = 16, 120
    venv = gym.make_vec(env_id, num_envs=num)
    venv.reset(seed=2026)
    rng = np.random.default_rng(5)
    fresh = np.zeros(num, dtype=bool)          # next-step autoreset: that step is a reset, reward 0 by definition
    counted, bottom = 0, 0
    for _ in range(beats):
        _, reward, terminated, truncated, info = venv.step(rng.uniform(-1, 1, (num, 1)).astype(np.float32))
        live = ~fresh
        assert not info["diverged"][live].any()
        assert np.all(reward[live] != 0.0), reward
        counted += int(live.sum())
        bottom += int((terminated & live).sum())
        if terminated[live].any():             # it ended at the bottom, eta <= env.min_eta
            assert np.all(info["eta"][terminated & live] <= venv.unwrapped.scene.env.min_eta)
        fresh = terminated | truncated
    assert counted >= num * beats * 0.9
    venv.close()


def test_the_gradient_tasks_have_a_constant_relative_gradient():
    """ln eta rises by alpha per L along the gradient at every height, far below and above the start
    (where 0.1.0's linear field had its floor, and its relative gradient fell as 1 / (1 + alpha y))."""
    env = gym.make("Viscotaxis-v0").unwrapped
    env.reset(seed=0)
    y = np.array([-7.0, -2.5, 0.0, 10.0, 25.0])
    log_eta = env.engine.swimmers.log_viscosity(np.stack([np.zeros_like(y), y], axis=1), np.zeros(5, dtype=np.intp))
    np.testing.assert_allclose(np.diff(log_eta) / np.diff(y), 0.4, rtol=1e-12)


def test_no_landscape_episode_starts_near_its_top():
    env = gym.make("ViscotaxisLandscape-v0")
    f = env.unwrapped.scene.field
    assert f.boundary == "periodic"
    for seed in [777001, *range(40)]:
        env.reset(seed=seed)
        engine = env.unwrapped.engine
        d = top_distance(engine.swimmers.field.grids[0], f.spacing, True, engine.log_top[0], engine.start_com[0])
        assert START_TOP_DISTANCE <= d < math.inf, (seed, d)
        _, _, terminated, _, _ = env.step(np.zeros(1, np.float32))
        assert not terminated, seed


def test_top_distance_against_a_grid_written_out():
    """One top node at (x, y) = (2, 1) on a grid centred on the origin; periodic images count."""
    grid = np.zeros((8, 8))
    grid[5, 6] = 1.0                             # x0 = y0 = -1.75 at spacing 0.5: node (6, 5) is at (1.25, 0.75)
    assert top_distance(grid, 0.5, False, 0.5, (0.0, 0.0)) == pytest.approx(math.hypot(1.25, 0.75))
    assert top_distance(grid, 0.5, True, 0.5, (-1.75, 0.75)) == pytest.approx(1.0)   # through the edge: 4 L period
    assert top_distance(grid, 0.5, False, 0.5, (-1.75, 0.75)) == pytest.approx(3.0)
    assert top_distance(grid, 0.5, False, 2.0, (0.0, 0.0)) == math.inf
