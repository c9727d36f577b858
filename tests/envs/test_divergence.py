"""Failed simulations: the episode is truncated with a reason, observations stay finite, only the
failed sub-environment ends, and a failed warm-up beat ends the episode at the first step."""
import math

import gymnasium as gym
import numpy as np


def test_divergence_truncates_with_a_reason_and_finite_observations():
    env = gym.make("Viscotaxis-v0")
    obs0, _ = env.reset(seed=0)
    env.unwrapped.swimmers.pos[0, 3] = np.nan                  # corrupt the state
    for _ in range(2):                                         # stepping on stays finite
        obs, r, te, tr, info = env.step(np.zeros(1, np.float32))
        assert tr and not te and r == 0.0 and info["diverged"]
        assert "Newton" in info["reason"] or "non-finite" in info["reason"]
        assert np.isfinite(obs).all() and np.array_equal(obs, obs0) and np.isfinite(info["com"]).all()
    obs, info = env.reset()
    assert not info["diverged"] and np.isfinite(obs).all()


def test_divergence_in_the_vector_env_ends_only_that_episode():
    venv = gym.make_vec("Viscotaxis-v0", num_envs=3)
    venv.reset(seed=0)
    venv.engine.swimmers.pos[1, 2] = np.inf
    obs, r, te, tr, info = venv.step(np.zeros((3, 1), np.float32))
    assert tr.tolist() == [False, True, False] and np.isfinite(obs).all() and np.isfinite(r).all()
    assert info["_reason"].tolist() == [False, True, False] and isinstance(info["reason"][1], str)
    obs, r, te, tr, info = venv.step(np.zeros((3, 1), np.float32))   # autoreset of env 1
    assert not tr.any() and info["beat"].tolist() == [2, 0, 2] and "reason" not in info


def test_failed_warm_up_beat_ends_the_episode_at_the_first_step(monkeypatch):
    env = gym.make("Viscotaxis-v0").unwrapped
    env.reset(seed=0)
    sw = env.swimmers
    place_rods = sw.reset

    def corrupted_rods(*args, **kwargs):                    # the rods of the next reset, with a NaN bead
        place_rods(*args, **kwargs)
        sw.pos[0, 4] = np.nan

    monkeypatch.setattr(sw, "reset", corrupted_rods)
    obs, info = env.reset(options={"theta": 0.5})            # its warm-up beat fails
    monkeypatch.undo()
    assert info["diverged"] and info["reason"].startswith("warm-up beat")
    assert np.isfinite(obs).all() and obs[0] == np.float32(math.cos(0.5))
    assert np.isfinite(env.engine.obs).all()
    obs, r, te, tr, info = env.step(np.zeros(1, np.float32))
    assert tr and info["reason"].startswith("warm-up beat") and np.isfinite(obs).all()
