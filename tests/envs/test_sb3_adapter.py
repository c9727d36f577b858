"""The stable-baselines3 adapter: SB3 step semantics against the single env, terminal_observation
and TimeLimit.truncated, and PPO training on the native batch."""
import warnings

import gymnasium as gym
import numpy as np
import pytest

from tests.envs.common import UP, actions


def test_sb3_adapter_semantics_match_the_single_env():
    from viscogym.envs.sb3_adapter import SB3VecEnv

    num = 2
    adapter = SB3VecEnv("Viscotaxis-v0", num_envs=num, max_beats=3)
    adapter.seed(5)
    obs = adapter.reset()
    acts = actions(4, num)
    steps = [adapter.step(a) for a in acts]
    for i in range(num):
        env = gym.make("Viscotaxis-v0", max_beats=3)
        o, _ = env.reset(seed=5 + i)
        assert np.array_equal(o, obs[i])
        for t in range(3):
            o, r, te, tr, _ = env.step(acts[t, i])
            assert r == pytest.approx(steps[t][1][i], rel=1e-6) and steps[t][2][i] == (te or tr)
        sb3_obs, _, dones, infos = steps[2]
        assert dones[i] and infos[i]["TimeLimit.truncated"]
        assert np.array_equal(infos[i]["terminal_observation"], o)
        o, _ = env.reset()                 # SB3 resets in the same step
        assert np.array_equal(sb3_obs[i], o)
        o, *_ = env.step(acts[3, i])
        assert np.array_equal(steps[3][0][i], o)


@pytest.mark.slow
def test_ppo_trains_on_the_native_batch():
    from stable_baselines3 import PPO

    from viscogym.envs.sb3_adapter import SB3VecEnv

    adapter = SB3VecEnv("Viscotaxis-v0", num_envs=4, max_beats=10)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        model = PPO("MlpPolicy", adapter, n_steps=16, batch_size=16, seed=0)
        model.learn(64)
    assert model.num_timesteps >= 64


# ------------------------------------------------- terminal_observation and TimeLimit.truncated
def _single_episode(seed, acts, options=None, corrupt=False, **kwargs):
    """The observations of one single-env episode (reset, then the actions until done), its last
    info, and the observation of the next (unseeded) reset."""
    env = gym.make("Viscotaxis-v0", **kwargs).unwrapped
    obs, _ = env.reset(seed=seed, options=options)
    if corrupt:
        env.swimmers.pos[0, 3] = np.nan
    trace = [obs]
    for a in acts:
        obs, _, te, tr, info = env.step(a)
        trace.append(obs)
        if te or tr:
            break
    obs, _ = env.reset()
    return trace, (te, tr, info), obs, env


def _sb3_run(adapter, acts, until):
    """Step the adapter until sub-env ``until`` is done; the (obs, rewards, dones, infos) of every step."""
    steps = []
    for a in acts:
        steps.append(adapter.step(a))
        if steps[-1][2][until]:
            return steps
    raise AssertionError("the episode did not end")


def test_sb3_terminal_observation_at_truncation_termination_and_both():
    """(a) truncation at max_beats: TimeLimit.truncated True; (b) termination at target_eta: False;
    terminated and truncated in the same step: False (SB3 bootstraps only a truncation); always
    terminal_observation = the last observation of the single env with the same seed and actions."""
    from viscogym.envs.sb3_adapter import SB3VecEnv

    acts = actions(30, 2, seed=3) * 0.1                      # gentle steering: env 0 keeps climbing
    # env 0 starts straight up the gradient and reaches eta = 1.2 within a few beats; env 1 goes down
    opts = [{"theta": UP}, {"theta": -UP}]
    trace, (te, tr, info), *_ = _single_episode(4, acts[:, 0], opts[0], target_eta=1.2, max_beats=30)
    assert te and not tr
    k = len(trace) - 1                                        # the beat of termination
    assert k >= 2
    for max_beats, want in ((30, False), (k, False), (k - 1, True)):
        adapter = SB3VecEnv("Viscotaxis-v0", num_envs=2, target_eta=1.2, max_beats=max_beats)
        adapter.seed(4)
        adapter.set_options(opts)
        obs = adapter.reset()
        steps = _sb3_run(adapter, acts, until=0)
        last, _, dones, infos = steps[-1]
        single, (te, tr, info), next_obs, _ = _single_episode(4, acts[:, 0], opts[0], target_eta=1.2,
                                                              max_beats=max_beats)
        assert np.array_equal(obs[0], single[0]) and len(steps) == len(single) - 1 == min(k, max_beats)
        assert (te, tr) == ((True, max_beats == k) if max_beats >= k else (False, True))
        assert dones[0] and infos[0]["TimeLimit.truncated"] is want, max_beats
        assert np.array_equal(infos[0]["terminal_observation"], single[-1])
        assert not np.array_equal(infos[0]["terminal_observation"], last[0])
        assert np.array_equal(last[0], next_obs)             # the first observation of the next episode
        assert infos[0]["eta"] == info["eta"] and infos[0]["beat"] == info["beat"]
        assert (infos[0]["eta"] >= 1.2) is te
        for obs_t, _, dones_t, infos_t in steps[:-1]:          # before the end: no terminal keys
            assert not dones_t[0] and "terminal_observation" not in infos_t[0]
            assert "TimeLimit.truncated" not in infos_t[0]
        if dones[1]:                                           # env 1 went down the gradient: truncated
            assert max_beats <= k and infos[1]["TimeLimit.truncated"] is True
        else:
            assert "terminal_observation" not in infos[1] and "TimeLimit.truncated" not in infos[1]


def test_sb3_terminal_observation_at_divergence():
    """(c) a failed simulation is a truncation: done, TimeLimit.truncated True (SB3: truncated and
    not terminated), reward 0, terminal_observation the last valid observation; the sub-env is
    reset in the same step and goes on like the single env."""
    from viscogym.envs.sb3_adapter import SB3VecEnv

    acts = actions(3, 2, seed=5)
    adapter = SB3VecEnv("Viscotaxis-v0", num_envs=2)
    adapter.seed(9)
    adapter.reset()
    adapter.engine.swimmers.pos[1, 3] = np.nan
    obs, rewards, dones, infos = adapter.step(acts[0])
    single, (te, tr, info), next_obs, env = _single_episode(10, acts[:, 1], corrupt=True)
    assert tr and not te and info["diverged"] and len(single) == 2
    assert dones.tolist() == [False, True] and rewards[1] == 0.0
    assert infos[1]["diverged"] and infos[1]["reason"] == info["reason"]
    assert infos[1]["TimeLimit.truncated"] is True
    assert np.array_equal(infos[1]["terminal_observation"], single[-1])
    assert np.array_equal(infos[1]["terminal_observation"], single[0])       # the last valid one
    assert np.array_equal(obs[1], next_obs) and np.isfinite(obs).all()
    assert "terminal_observation" not in infos[0]
    obs, rewards, dones, infos = adapter.step(acts[1])
    o, r, *_ = env.step(acts[1, 1])
    assert not dones.any() and not infos[1]["diverged"] and infos[1]["beat"] == 1
    assert np.array_equal(obs[1], o) and rewards[1] == np.float32(r)


@pytest.mark.bad_input(
    "`SB3VecEnv(id, num_envs=0)`, `venv.seed('x')`, `venv.set_attr('c0_max', -5.0)` (an attribute the vector "
    "env does not have)",
    "`viscogym.envs.sb3_adapter.SB3VecEnv`",
    "`TypeError` / `ValueError` / `AttributeError` naming the argument and what is allowed, as the vector env "
    "does (1 env, a TypeError from inside SB3, a value nobody read before)",
    section="scenes")
def test_the_adapter_refuses_what_it_would_otherwise_change_or_ignore():
    from viscogym.envs.sb3_adapter import SB3VecEnv

    with pytest.raises(ValueError, match=r"num_envs = 0: must be in \[1, "):
        SB3VecEnv("Viscotaxis-v0", num_envs=0)
    venv = SB3VecEnv("Viscotaxis-v0", num_envs=2, beads=10, max_beats=2)
    for seed, error in (("x", TypeError), (-1, ValueError), (2.0, TypeError), (True, TypeError),
                        (2 ** 32 - 2, ValueError)):           # as the vector env's reset(seed=...)
        with pytest.raises(error, match="seed = "):
            venv.seed(seed)
    with pytest.raises(AttributeError, match="no attribute 'c0_max'"):
        venv.set_attr("c0_max", -5.0)
    venv.seed(7)
    first = venv.reset()
    venv.seed(7)
    assert np.array_equal(venv.reset(), first)
