"""RL Baselines3 Zoo trains and replays the viscogym ids from the shipped zoo hyperparameter file
(baselines/zoo/ppo.yml), as a zoo user would run it: python -m rl_zoo3.train / rl_zoo3.enjoy."""
from __future__ import annotations

import inspect
import re
import subprocess
import sys
from pathlib import Path

import yaml
from stable_baselines3 import PPO

from viscogym.registration import ENVIRONMENTS

ZOO_FILE = Path(__file__).resolve().parents[2] / "baselines" / "zoo" / "ppo.yml"
ZOO_KEYS = {"n_envs", "n_timesteps", "policy", "normalize", "env_wrapper", "frame_stack", "callback",
            "vec_env_wrapper", "policy_kwargs", "normalize_kwargs"}
"""Keys RL Zoo itself consumes (everything else goes to the algorithm's constructor)."""


def test_the_zoo_file_has_every_id_and_only_keys_the_zoo_or_ppo_take():
    sections = yaml.safe_load(ZOO_FILE.read_text())
    assert set(sections) == set(ENVIRONMENTS)
    ppo_args = set(inspect.signature(PPO.__init__).parameters)
    for env_id, sec in sections.items():
        unknown = set(sec) - ZOO_KEYS - ppo_args
        assert not unknown, (env_id, unknown)
        assert isinstance(sec["policy_kwargs"], str) and sec["policy_kwargs"].startswith("dict(")


def _zoo(module, *args, cwd):
    return subprocess.run([sys.executable, "-m", module, "--algo", "ppo", "--env", "Viscotaxis-v0",
                           "--gym-packages", "viscogym", *args], cwd=cwd, capture_output=True, text=True, timeout=600)


def test_zoo_trains_and_replays_viscotaxis(tmp_path):
    logs = tmp_path / "logs"
    train = _zoo("rl_zoo3.train", "--conf-file", str(ZOO_FILE), "-n", "1024", "--seed", "0", "--log-folder",
                 str(logs), "--eval-freq", "-1", "--hyperparams", "n_envs:2", "n_steps:256", "batch_size:256",
                 "--env-kwargs", "max_beats:16", cwd=tmp_path)
    assert train.returncode == 0, train.stderr[-2000:]
    run = logs / "ppo" / "Viscotaxis-v0_1"
    assert (run / "Viscotaxis-v0.zip").exists()
    config = (run / "Viscotaxis-v0" / "config.yml").read_text()
    assert "dict(net_arch=[64, 64], log_std_init=-1.0)" in config        # read from the shipped file
    assert re.search(r"- - gamma\n\s+- 0\.99", config)
    enjoy = _zoo("rl_zoo3.enjoy", "-f", str(logs), "--exp-id", "1", "-n", "40", "--no-render", "--deterministic",
                 "--env-kwargs", "max_beats:16", cwd=tmp_path)
    assert enjoy.returncode == 0, enjoy.stderr[-2000:]
    lengths = re.findall(r"Episode Length (\d+)", enjoy.stdout)
    rewards = [float(x) for x in re.findall(r"Episode Reward: (-?[\d.]+)", enjoy.stdout)]
    assert lengths == ["16", "16"] and len(rewards) == 2
    assert all(-3.1 < r < 1.0 for r in rewards)        # 16 beats: ln(0.05) = -3.0 at the floor, +0.9 straight up
