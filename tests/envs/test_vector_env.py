"""The native vector env: make_vec, one compiled call per step, seeds s + i reproducing the single
envs bit for bit, next-step autoreset, per-env reset options and reset_mask."""
import warnings

import gymnasium as gym
import numpy as np
import pytest

from tests.envs.common import FAST, UP, actions, run_single
from viscogym.envs.vector_env import ViscotaxisVectorEnv


def test_make_vec_gives_the_native_env_with_next_step_autoreset():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        venv = gym.make_vec("Viscotaxis-v0", num_envs=5, **FAST)
    assert isinstance(venv, ViscotaxisVectorEnv)
    assert venv.metadata["autoreset_mode"] == gym.vector.AutoresetMode.NEXT_STEP
    assert venv.observation_space.shape == (5, 3) and venv.action_space.shape == (5, 1)
    venv.reset(seed=0)
    calls = venv.engine.physics_calls
    for _ in range(3):
        venv.step(np.zeros((5, 1), np.float32))
    assert venv.engine.physics_calls == calls + 3      # one compiled advance per step, for all swimmers


@pytest.mark.parametrize("env_id,kwargs", [("Viscotaxis-v0", {}),
                                           ("ViscotaxisRandomGradient-v0", {"sensing_noise": 0.1}),
                                           ("ViscotaxisNoisy-v0", {}),
                                           ("ViscotaxisEgocentric-v0", {"sensing_noise": 0.05}),
                                           ("ViscotaxisLandscape-v0", {})])
def test_vector_env_reproduces_the_single_envs(env_id, kwargs):
    """Env i of make_vec(...).reset(seed=s) is make(id).reset(seed=s + i), across autoresets."""
    num, seed, steps = 3, 11, 10
    kwargs = {"max_beats": 4, **kwargs}
    venv = gym.make_vec(env_id, num_envs=num, **kwargs)
    acts = actions(steps, num)
    obs, _ = venv.reset(seed=seed)
    vec = [(obs, np.zeros(num), np.zeros(num, bool), np.zeros(num, bool))]
    for a in acts:
        obs, r, te, tr, _ = venv.step(a)
        vec.append((obs, r, te, tr))
    for i in range(num):
        single = run_single(gym.make(env_id, **kwargs), seed + i, acts[:, i])
        for t, (o, r, te, tr) in enumerate(single):
            assert np.array_equal(o, vec[t][0][i]), (i, t)
            assert r == vec[t][1][i] and te == vec[t][2][i] and tr == vec[t][3][i], (i, t)


def test_vector_autoreset_step_returns_the_reset_observation():
    venv = gym.make_vec("Viscotaxis-v0", num_envs=2, max_beats=2)
    venv.reset(seed=0)
    zero = np.zeros((2, 1), np.float32)
    venv.step(zero)
    _, _, _, tr, info = venv.step(zero)
    assert tr.all() and (info["beat"] == 2).all()
    obs, r, te, tr, info = venv.step(zero)
    assert not tr.any() and not te.any() and (r == 0).all() and (info["beat"] == 0).all()
    assert info["_com"].all() and np.isfinite(obs).all()


def test_vector_reset_options_per_env_and_reset_mask():
    venv = gym.make_vec("Viscotaxis-v0", num_envs=3)
    thetas = np.array([0.1, 0.2, 0.3])
    venv.reset(seed=0, options={"theta": thetas, "position": (1.0, 2.0)})
    assert np.array_equal(venv.engine.start_theta, thetas)
    assert np.array_equal(venv.engine.start_com, np.tile([1.0, 2.0], (3, 1)))
    venv.step(np.zeros((3, 1), np.float32))
    before = venv.engine.swimmers.pos.copy()
    _, info = venv.reset(options={"reset_mask": np.array([False, True, False]), "theta": 2.0})
    assert np.array_equal(venv.engine.swimmers.pos[[0, 2]], before[[0, 2]])    # the others did not move
    assert venv.engine.start_theta[1] == 2.0 and info["beat"][1] == 0 and info["beat"][0] == 1


def test_vector_next_step_autoreset_terminal_and_reset_observations():
    """NEXT_STEP: the step that ends an episode returns its last observation (what SB3 calls the
    terminal observation) and the ending flags; the next step resets that sub-env instead of
    applying its action and returns its reset observation, reward 0, terminated = truncated =
    False, beat 0. Env 1 climbs to target_eta (termination at beat 2), env 0 runs to max_beats = 3
    (truncation); both against the single env with the same seed, options and actions."""
    kwargs = {"target_eta": 1.15, "max_beats": 3}
    thetas = np.array([0.0, UP])
    acts = actions(6, 2, seed=2) * 0.1

    def vector_run(acts):
        venv = gym.make_vec("Viscotaxis-v0", num_envs=2, **kwargs)
        obs, info = venv.reset(seed=20, options={"theta": thetas})
        out = [(obs, np.zeros(2), np.zeros(2, bool), np.zeros(2, bool), info["beat"])]
        for a in acts:
            obs, r, te, tr, info = venv.step(a)
            out.append((obs, r, te, tr, info["beat"]))
        return out

    vec = vector_run(acts)
    for i in range(2):
        env = gym.make("Viscotaxis-v0", **kwargs)
        obs, _ = env.reset(seed=20 + i, options={"theta": thetas[i]})
        assert np.array_equal(vec[0][0][i], obs)
        t = 0
        while True:                                    # the first episode, to its end
            t += 1
            obs, r, te, tr, info = env.step(acts[t - 1, i])
            assert np.array_equal(vec[t][0][i], obs) and vec[t][1][i] == r, (i, t)
            assert (vec[t][2][i], vec[t][3][i]) == (te, tr) and vec[t][4][i] == info["beat"]
            if te or tr:
                break
        assert (t, te, tr) == ((3, False, True) if i == 0 else (2, True, False))
        obs, info = env.reset()                        # the generator runs on: a random start angle
        t += 1
        assert np.array_equal(vec[t][0][i], obs) and vec[t][1][i] == 0.0, (i, t)
        assert not vec[t][2][i] and not vec[t][3][i] and vec[t][4][i] == 0
        t += 1
        obs, r, te, tr, info = env.step(acts[t - 1, i])  # the new episode goes on
        assert np.array_equal(vec[t][0][i], obs) and vec[t][1][i] == r and vec[t][4][i] == 1
    # the action given in an autoreset step is ignored (env 1 resets at step 3, env 0 at step 4)
    other = acts.copy()
    other[2, 1] = -other[2, 1] + 0.5
    other[3, 0] = -other[3, 0] + 0.5
    again = vector_run(other)
    for t in range(5):
        for u, v in zip(vec[t], again[t]):
            assert np.array_equal(u, v), t
