"""``viscogym bench ppo``: stable-baselines3 PPO's training rate on the orientation model and on the
bead chain, against PPO's own ceiling, in one run.

The ceiling is PPO on a vector env of the same spaces and number of envs whose step costs nothing
(zeros, never done): what is left is stable-baselines3's rollout collection (the policy's forward
pass, the rollout buffer) and its update (``n_epochs`` passes of minibatch gradient steps). The
hyperparameters are those of ``baselines/hyperparams/ppo.yml`` for Viscotaxis-v0 (64 envs, 64
steps per rollout, batch 1024, 10 epochs), torch on one thread. Each configuration trains
``updates`` updates after one untimed update (compilation, torch's first calls).
"""
from __future__ import annotations

import json
import os
import time

import numpy as np

from viscogym.utils.tables import format_table

ENV_ID = "Viscotaxis-v0"
PPO_KWARGS = {"n_steps": 64, "batch_size": 1024, "n_epochs": 10, "learning_rate": 3e-4, "gamma": 0.99,
              "gae_lambda": 0.95, "clip_range": 0.2, "policy_kwargs": {"net_arch": [64, 64], "log_std_init": -1.0}}
NUM_ENVS = 64


def _null_env(like):
    """A VecEnv with the spaces and num_envs of ``like`` whose step returns zeros at no cost."""
    from stable_baselines3.common.vec_env import VecEnv

    class NullVecEnv(VecEnv):
        def __init__(self):
            super().__init__(like.num_envs, like.observation_space, like.action_space)
            self._obs = np.zeros((like.num_envs,) + like.observation_space.shape, dtype=like.observation_space.dtype)
            self._zeros = np.zeros(like.num_envs, dtype=np.float32)
            self._dones = np.zeros(like.num_envs, dtype=bool)
            self._infos = [{} for _ in range(like.num_envs)]

        def reset(self):
            return self._obs.copy()

        def step_async(self, actions):
            pass

        def step_wait(self):
            return self._obs.copy(), self._zeros.copy(), self._dones.copy(), [dict() for _ in self._infos]

        def close(self):
            pass

        def get_attr(self, attr_name, indices=None):
            return [None] * self.num_envs

        def set_attr(self, attr_name, value, indices=None):
            pass

        def env_method(self, method_name, *args, indices=None, **kwargs):
            return [None] * self.num_envs

        def env_is_wrapped(self, wrapper_class, indices=None):
            return [False] * self.num_envs

    return NullVecEnv()


def _rate(venv, updates: int) -> float:
    """Beats (env steps summed over the envs) per second of PPO training on ``venv``."""
    import torch
    from stable_baselines3 import PPO

    torch.set_num_threads(1)
    model = PPO("MlpPolicy", venv, seed=0, verbose=0, device="cpu", **PPO_KWARGS)
    per_update = PPO_KWARGS["n_steps"] * venv.num_envs
    model.learn(per_update)                                   # untimed: first calls
    t0 = time.perf_counter()
    model.learn(updates * per_update, reset_num_timesteps=False)
    return updates * per_update / (time.perf_counter() - t0)


def measure(updates: int = 4) -> list[dict]:
    from viscogym.envs.sb3_adapter import SB3VecEnv

    spp = SB3VecEnv(ENV_ID, num_envs=NUM_ENVS, model="spp")
    rows = [{"env": "no env (PPO's ceiling)", "beats_per_s": _rate(_null_env(spp), updates)},
            {"env": f"{ENV_ID}, orientation model", "beats_per_s": _rate(spp, updates)},
            {"env": f"{ENV_ID}, bead chain", "beats_per_s": _rate(SB3VecEnv(ENV_ID, num_envs=NUM_ENVS), updates)}]
    for r in rows:
        r["of_ceiling"] = r["beats_per_s"] / rows[0]["beats_per_s"]
    return rows


def run(quick: bool = False, as_json: bool = False) -> int:
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    rows = measure(1 if quick else 4)
    if as_json:
        print(json.dumps({"num_envs": NUM_ENVS, "ppo": PPO_KWARGS, "rows": rows}))
        return 0
    print(format_table(rows, [("env", "training on", None), ("beats_per_s", "beats/s", ".4g"),
                              ("of_ceiling", "of the ceiling", ".2f")],
                       title=f"stable-baselines3 PPO, {NUM_ENVS} envs, the Viscotaxis-v0 hyperparameters, torch on "
                             f"one thread (load average {load:.2f} at the start)"))
    return 0
