"""Seeding and determinism: the same seed gives the same episodes bit for bit, the start angle and
gradient direction come from the seeded generator, and reset options set the start exactly."""
import math

import gymnasium as gym
import numpy as np
import pytest

from tests.envs.common import FAST, actions
from viscogym.analysis import fits as analysis
from viscogym.simulation.swimmers import Swimmers


@pytest.mark.parametrize("env_id,kwargs", [("Viscotaxis-v0", {}),
                                           ("ViscotaxisRandomGradient-v0", {"sensing_noise": 0.2}),
                                           ("ViscotaxisNoisy-v0", {}),
                                           ("ViscotaxisEgocentric-v0", {"sensing_noise": 0.05}),
                                           ("ViscotaxisLandscape-v0", {})])
def test_same_seed_same_episode_bit_for_bit(env_id, kwargs):
    acts = actions(8)
    runs = []
    for _ in range(2):
        env = gym.make(env_id, **FAST, **kwargs)
        obs, info = env.reset(seed=7)
        trace = [(obs, info)]
        for a in acts:
            trace.append(env.step(a))
        obs, info = env.reset()            # the second episode continues the generator
        trace.append((obs, info))
        runs.append(trace)
    for x, y in zip(*runs):
        for u, v in zip(x, y):
            if isinstance(u, dict):
                assert u.keys() == v.keys()
                for k in u:
                    assert np.array_equal(u[k], v[k]), k
            else:
                assert np.array_equal(u, v)
    other = gym.make(env_id, **FAST, **kwargs).reset(seed=8)[0]
    assert not np.array_equal(other, runs[0][0][0])


def test_start_angle_and_direction_are_drawn_from_the_seeded_generator():
    env = gym.make("ViscotaxisRandomGradient-v0").unwrapped
    thetas, dirs = [], []
    for seed in range(40):
        env.reset(seed=seed)
        thetas.append(env.engine.start_theta[0])
        dirs.append(env.engine.direction[0])
        rng = np.random.default_rng(seed)
        assert env.engine.start_theta[0] == rng.uniform(-math.pi, math.pi)
        assert env.engine.direction[0] == rng.uniform(-math.pi, math.pi)
    assert min(thetas) >= -math.pi and max(thetas) < math.pi and np.std(thetas) > 1.0
    assert np.std(dirs) > 1.0
    fixed = gym.make("Viscotaxis-v0").unwrapped
    fixed.reset(seed=1)
    assert fixed.engine.direction[0] == pytest.approx(math.pi / 2)


def test_reset_options_set_the_start_exactly():
    env = gym.make("Viscotaxis-v0").unwrapped
    theta0, xy = 1.234, (0.5, -2.0)
    obs, info = env.reset(seed=0, options={"theta": theta0, "position": xy})
    # the same straight rod, one beat at C0 = 0, through the physics API directly
    sw = Swimmers(env.scene, batch=1)
    sw.reset(np.array([theta0]), np.array([xy]))
    spb = env.scene.run.samples_per_beat
    s = sw.advance(1, spb, raise_on_divergence=False)
    assert np.array_equal(info["com"], s.com[0, -1])
    assert info["theta"] == pytest.approx(analysis.beat_average(s.theta, spb)[0, 0], abs=1e-13)
    assert obs[0] == np.float32(math.cos(info["theta"])) and obs[1] == np.float32(math.sin(info["theta"]))
    assert env.engine.start_theta[0] == theta0 and tuple(env.engine.start_com[0]) == xy
    assert info["beat"] == 0
    x, y = s.com[0, -1]
    assert info["eta"] == pytest.approx(math.exp(0.4 * y), rel=1e-14)      # Viscotaxis-v0: ln eta = 0.4 y / L
    # the direction option of the random-gradient variant
    rnd = gym.make("ViscotaxisRandomGradient-v0").unwrapped
    _, info = rnd.reset(seed=0, options={"direction": 0.3})
    assert info["direction"] == 0.3
    params = rnd.swimmers.field.params[0]
    assert params["dx"] == math.cos(0.3) and params["dy"] == math.sin(0.3)
    with pytest.raises(ValueError, match="unknown"):
        env.reset(options={"angle": 1.0})
