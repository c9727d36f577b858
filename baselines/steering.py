"""The interface every hand-made policy shares, and the steering they are built from.

Every policy acts on a batch of ``n`` environments (a native vector env, or ``n = 1`` for a single
env) and keeps whatever per-episode memory it needs::

    policy.reset(num_envs)               # new episodes in all n environments
    actions = policy.act_batch(obs)      # obs (n, 3) -> actions (n, 1) float32 in [-1, 1]
    policy.reset_envs(mask)              # new episodes in the environments of the bool mask
    action = policy.act(obs)             # single env: obs (3,) -> action (1,)  (after reset(1))

The policies themselves are in :mod:`baselines.policies` and :mod:`baselines.landscape`.
"""
from __future__ import annotations

import math

import numpy as np

from viscogym.utils.angles import wrap

GRADIENT_UP = math.pi / 2
"""Gradient direction of Viscotaxis-v0 (+y), radians from +x."""



def heading(obs: np.ndarray) -> np.ndarray:
    """Heading theta of each row of a batch of observations (n, 3)."""
    obs = np.asarray(obs, dtype=np.float64)
    return np.arctan2(obs[:, 1], obs[:, 0])


def steer(theta, target, gain: float = 0.3, deadband: float = 0.0) -> np.ndarray:
    """Saturated proportional steering: the action that turns heading theta towards target.

    error = wrap(target - theta) > 0 needs an anticlockwise turn, i.e. C0 < 0, i.e. a negative
    action: action = -clip(error / gain, -1, 1); 0 when |error| < deadband (there passive
    viscotaxis, Omega = Omega1 alpha cos theta, holds the heading). gain is the error (rad) at which
    the action saturates.
    """
    err = wrap(np.asarray(target, dtype=np.float64) - np.asarray(theta, dtype=np.float64))
    act = -np.clip(err / gain, -1.0, 1.0)
    if deadband > 0.0:
        act = np.where(np.abs(err) < deadband, 0.0, act)
    return act


class Policy:
    """The common interface (see the module docstring). Subclasses implement :meth:`_act`."""

    name = "policy"
    deterministic = True
    observations: tuple[str, ...] | None = ("compass",)
    """The observation modes (env.observation) the policy reads; None: any."""

    def __init__(self):
        self.num_envs = 0

    def check_observation(self, env_id: str, mode: str) -> None:
        """ValueError when the env ``env_id`` observes ``mode``, which this policy cannot read."""
        if self.observations is not None and mode not in self.observations:
            raise ValueError(f"policy {self.name}: reads the {' or '.join(self.observations)} observation; "
                             f"{env_id} gives the {mode} one")

    def reset(self, num_envs: int = 1) -> None:
        self.num_envs = int(num_envs)

    def reset_envs(self, mask) -> None:
        """New episodes in the environments of the bool mask (their next obs is a reset obs)."""

    def act_batch(self, obs, info=None) -> np.ndarray:
        obs = np.asarray(obs, dtype=np.float32)
        obs = obs.reshape(-1, obs.shape[-1])
        if obs.shape[0] != self.num_envs:
            raise ValueError(f"{type(self).__name__}: {obs.shape[0]} observations for num_envs = "
                             f"{self.num_envs}; call reset(num_envs) first")
        act = np.asarray(self._act(obs, info), dtype=np.float64).reshape(-1, 1)
        return np.clip(act, -1.0, 1.0).astype(np.float32)

    def act(self, obs, info=None) -> np.ndarray:
        """Single env (after ``reset(1)``): one observation (3,) -> action (1,)."""
        if self.num_envs != 1:
            self.reset(1)
        return self.act_batch(np.asarray(obs)[None], info)[0]

    def _act(self, obs: np.ndarray, info) -> np.ndarray:
        raise NotImplementedError
