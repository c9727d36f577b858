"""The VecEnv wrapper stack of the PPO baselines, and the observation features for PPO on
ViscotaxisRandomGradient-v0, computed from the observations only.

The field is linear in position, so between two beats the sensed eta changes by
eta_t - eta_{t-1} ~ alpha v cos(heading - gradient direction): about 0.059 per beat straight up
the gradient at eta0. A policy that sees the last few headings with these changes can tell where the
gradient is; raw ln eta values, whose beat-to-beat changes are small against their range, make that
much harder to learn for an MLP on stacked frames (baselines/README.md has the measurements).

:class:`SensedFeatures` turns each observation (cos theta, sin theta, ln eta) into

- ``egocentric = False``: (cos theta, sin theta, ln eta, rate);
- ``egocentric = True``: (turn, rate, ln eta), turn = wrap(theta_t - theta_{t-1}) / 0.1 rad, the
  turn of the last beat in units of about the fastest turn the action allows. Without the absolute
  heading the features are the same for every gradient direction (the task is symmetric under
  rotations), and a stack of them still fixes the heading relative to the gradient (rates at two
  headings a known turn apart);

with rate = ``scale`` * (eta_t - eta_{t-1}); turn and rate are 0 at an episode's first observation.
:class:`VecSensedFeatures` applies it to a stable-baselines3 VecEnv.

:func:`make_vec_env` builds the whole wrapper stack of a hyperparameter section
(``baselines/hyperparams/<algo>.yml``)::

    SB3VecEnv(env id, n_envs) -> VecMonitor -> VecSensedFeatures (if eta_rate) -> VecFrameStack (if frame_stack > 1)

the order of RL Zoo (its ``vec_env_wrapper`` before its ``frame_stack``). Training
(:mod:`baselines.train`) and the evaluation of trained agents (:func:`baselines.evaluation.rollout`
of a :class:`baselines.policies.SB3Agent`) both build their env with it, so an agent is evaluated
on exactly the observations it was trained on.
"""
from __future__ import annotations

import numpy as np
from gymnasium import spaces
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvWrapper

from viscogym.utils.angles import wrap

RATE_BOUND = 10.0
TURN_UNIT = 0.1
"""rad per beat: about the turn at |action| = 1 with c0_max = 0.3 (0.097 rad per beat)."""


class SensedFeatures:
    """Per-environment feature state (the previous eta and heading); see the module docstring."""

    def __init__(self, num_envs: int, scale: float = 10.0, egocentric: bool = False):
        self.scale, self.egocentric = float(scale), bool(egocentric)
        self.prev_eta = np.zeros(num_envs)
        self.prev_theta = np.zeros(num_envs)

    @property
    def width(self) -> int:
        return 3 if self.egocentric else 4

    def space(self) -> spaces.Box:
        if self.egocentric:
            low, high = [-40.0, -RATE_BOUND, -20.0], [40.0, RATE_BOUND, 20.0]
        else:
            low, high = [-1.0, -1.0, -20.0, -RATE_BOUND], [1.0, 1.0, 20.0, RATE_BOUND]
        return spaces.Box(np.array(low, dtype=np.float32), np.array(high, dtype=np.float32), dtype=np.float32)

    def compute(self, obs: np.ndarray, start: np.ndarray, prev_eta: np.ndarray, prev_theta: np.ndarray):
        """(features (n, width) float32, eta, theta) of obs (n, 3) given the previous eta and theta."""
        obs = np.asarray(obs, dtype=np.float32)
        eta = np.exp(obs[:, 2].astype(np.float64))
        theta = np.arctan2(obs[:, 1].astype(np.float64), obs[:, 0].astype(np.float64))
        rate = np.where(start, 0.0, self.scale * (eta - prev_eta))
        rate = np.clip(rate, -RATE_BOUND, RATE_BOUND)
        if self.egocentric:
            turn = wrap(theta - prev_theta)
            turn = np.where(start, 0.0, turn / TURN_UNIT)
            out = np.stack([turn, rate, obs[:, 2].astype(np.float64)], axis=1)
        else:
            out = np.concatenate([obs.astype(np.float64), rate[:, None]], axis=1)
        return out.astype(np.float32), eta, theta

    def __call__(self, obs: np.ndarray, start: np.ndarray) -> np.ndarray:
        """Features of a batch of observations (one per env); start marks episodes' first observations."""
        out, self.prev_eta, self.prev_theta = self.compute(obs, start, self.prev_eta, self.prev_theta)
        return out


class VecSensedFeatures(VecEnvWrapper):
    """Replace the observations of a VecEnv by :class:`SensedFeatures` (terminal observations too)."""

    def __init__(self, venv: VecEnv, scale: float = 10.0, egocentric: bool = False):
        self.features = SensedFeatures(venv.num_envs, scale, egocentric)
        super().__init__(venv, observation_space=self.features.space())

    def reset(self):
        return self.features(self.venv.reset(), np.ones(self.num_envs, dtype=bool))

    def step_wait(self):
        obs, rewards, dones, infos = self.venv.step_wait()
        f = self.features
        for i in np.flatnonzero(dones):
            term = infos[i].get("terminal_observation")
            if term is not None:
                infos[i]["terminal_observation"] = f.compute(np.asarray(term)[None], np.zeros(1, dtype=bool),
                                                             f.prev_eta[i:i + 1], f.prev_theta[i:i + 1])[0][0]
        return f(obs, dones), rewards, dones, infos


def make_vec_env(env_id: str, cfg: dict, n_envs: int | None = None, seed: int | None = None, **env_kwargs) -> VecEnv:
    """The VecEnv of the hyperparameter section ``cfg`` (see the module docstring): ``n_envs``
    sub-environments (default ``cfg["n_envs"]``) of the native vector env of ``env_id`` through
    :class:`~viscogym.envs.sb3_adapter.SB3VecEnv`, with ``cfg["env_kwargs"]`` updated by
    ``env_kwargs`` (e.g. ``max_beats``). ``seed``: sub-environment i is reset with ``seed + i`` at
    the next ``reset()`` (SB3's ``VecEnv.seed``)."""
    from stable_baselines3.common.vec_env import VecFrameStack, VecMonitor

    from viscogym.envs.sb3_adapter import SB3VecEnv

    kwargs = {**(cfg.get("env_kwargs") or {}), **env_kwargs}
    venv = VecMonitor(SB3VecEnv(env_id, num_envs=int(n_envs or cfg["n_envs"]), **kwargs))
    if cfg.get("eta_rate"):
        if venv.observation_space.shape != (3,):
            raise ValueError(f"eta_rate: the features of baselines.wrappers need the compass observation (cos theta, "
                             f"sin theta, ln eta); {env_id} observes {venv.observation_space.shape}")
        venv = VecSensedFeatures(venv, float(cfg["eta_rate"]), bool(cfg.get("egocentric", False)))
    if int(cfg.get("frame_stack", 1) or 1) > 1:
        venv = VecFrameStack(venv, n_stack=int(cfg["frame_stack"]))
    if seed is not None:
        venv.seed(seed)
    return venv
