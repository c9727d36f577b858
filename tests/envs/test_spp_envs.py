"""Every id on the orientation model (``gym.make(id, model="spp")``): the API checkers, the native
vector env against the single envs bit for bit, rendering, and the same rewards as the chain's
rules (the reward is the climb in ln eta of wherever the model put the swimmer)."""
import json
import subprocess
import sys
import warnings

import gymnasium as gym
import numpy as np
import pytest

from tests.envs.common import FAST, IDS, actions, run_single, viscotaxis_log_eta


@pytest.mark.parametrize("env_id", IDS)
def test_checkers_pass_without_warnings_on_spp(env_id):
    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env = gym.make(env_id, model="spp", **FAST)
        assert env.unwrapped.scene.model.kind == "spp"
        check_env(env.unwrapped)
        sb3_check_env(gym.make(env_id, model="spp", **FAST), warn=True)


@pytest.mark.parametrize("env_id", IDS)
def test_spp_vector_env_reproduces_the_single_envs(env_id):
    """Env i of make_vec(...).reset(seed=s) is make(id).reset(seed=s + i), across autoresets, with
    the noise and landscapes of the ids."""
    num, seed, steps = 3, 5, 9
    kwargs = {"max_beats": 4, "model": "spp"}
    venv = gym.make_vec(env_id, num_envs=num, **kwargs)
    acts = actions(steps, num)
    obs, _ = venv.reset(seed=seed)
    vec = [obs]
    rewards = [np.zeros(num)]
    for a in acts:
        obs, r, _, _, _ = venv.step(a)
        vec.append(obs)
        rewards.append(r)
    for i in range(num):
        for t, (o, r, _, _) in enumerate(run_single(gym.make(env_id, **kwargs), seed + i, acts[:, i])):
            assert np.array_equal(o, vec[t][i]) and r == rewards[t][i], (i, t)


def test_spp_reward_is_the_climb_of_the_observed_centre():
    env = gym.make("Viscotaxis-v0", model="spp")
    env.reset(seed=2)
    y0 = env.unwrapped.engine.com[0, 1]
    total = 0.0
    for a in actions(20):
        _, r, _, _, info = env.step(a)
        total += r
    assert total == pytest.approx(viscotaxis_log_eta(info["com"][1]) - viscotaxis_log_eta(y0), abs=1e-12)


def test_spp_renders_the_swimmer_as_a_rod_of_length_L():
    env = gym.make("ViscotaxisLandscape-v0", model="spp", render_mode="rgb_array", max_beats=3)
    env.reset(seed=0)
    env.step(np.zeros(1, np.float32))
    frame = env.render()
    assert frame.shape == (400, 400, 3) and frame.dtype == np.uint8
    pos = env.unwrapped.swimmers.pos[0]
    assert np.hypot(*(pos[0] - pos[-1])) == pytest.approx(1.0)


def test_measure_on_spp_reports_the_tables_omega1():
    """viscogym measure in the paper's comoving gradient on the SPP: Omega1 is the table's at C0 = 0
    and Sp^4 = 100 (read from the shipped JSON here), within the fit's 1e-3."""
    from viscogym.simulation.rates import shipped_dir

    out = subprocess.run([sys.executable, "-m", "viscogym", "measure", "viscotaxis-paper", "--set", "model.kind='spp'",
                          "--json"], capture_output=True, text=True, check=True)
    result = json.loads(out.stdout)
    table = json.loads((shipped_dir() / "paper.json").read_text())
    c0 = np.linspace(table["c0"]["min"], table["c0"]["min"] + table["c0"]["step"] * (table["c0"]["count"] - 1),
                     table["c0"]["count"])
    j = round((2.0 - table["log10_sp4"]["min"]) / table["log10_sp4"]["step"])
    assert result["omega1_tau"] == pytest.approx(table["omega1"][j][int(np.argmin(abs(c0)))], rel=1e-3)
    assert result["amplitude"] is None
