"""Seeded evaluation episodes of a policy on the native vector env, and their metrics.

One call runs ``episodes`` episodes at once: ``gym.make_vec(env_id, num_envs=episodes)`` reset with
``seed``, so episode i has reset seed ``seed + i`` (the vector env's convention) for every policy,
and reproduces ``gym.make(env_id).reset(seed=seed + i)`` with the same actions bit for bit.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import gymnasium as gym
import numpy as np

import viscogym  # noqa: F401  (registers the environments)

from .policies import Policy, wrap

EVAL_SEED = 1_000_000
"""Reset seed of the first evaluation episode (episode i: EVAL_SEED + i); far from training seeds."""

HEADING_TOLERANCE = math.radians(30.0)
"""'Heading up the gradient' means within 30 degrees of it."""


@dataclass
class Episodes:
    """The recorded evaluation episodes of one policy (n episodes, T beats at most).

    com (n, T + 1, 2): centre of mass after the reset's warm-up beat (index 0) and after each beat;
    theta (n, T + 1): beat-averaged heading of the observations; action (n, T); reward (n, T);
    direction (n,): gradient direction; length (n,): beats stepped before the episode ended;
    diverged (n,): the simulation failed.
    """

    policy: str
    env_id: str
    seed: int
    com: np.ndarray
    theta: np.ndarray
    action: np.ndarray
    reward: np.ndarray
    direction: np.ndarray
    length: np.ndarray
    diverged: np.ndarray
    wall_s: float

    @property
    def n(self) -> int:
        return len(self.length)

    def returns(self) -> np.ndarray:
        return self.reward.sum(axis=1)

    def climb(self) -> np.ndarray:
        """Gain along the gradient direction per beat, L / tau: (r_end - r_start) . d / beats."""
        idx = np.arange(self.n)
        disp = self.com[idx, self.length] - self.com[:, 0]
        d = np.stack([np.cos(self.direction), np.sin(self.direction)], axis=1)
        return (disp * d).sum(axis=1) / np.maximum(self.length, 1)

    def beats_to_heading(self, tolerance: float = HEADING_TOLERANCE) -> np.ndarray:
        """Beats until the observed heading is first within ``tolerance`` of the gradient (0: already
        at the reset observation); NaN if it never is within the episode."""
        err = np.abs(wrap(self.theta - self.direction[:, None]))
        valid = np.arange(self.theta.shape[1])[None, :] <= self.length[:, None]
        hit = (err < tolerance) & valid
        first = np.argmax(hit, axis=1).astype(float)
        first[~hit.any(axis=1)] = np.nan
        return first

    def angle_to_gradient(self) -> np.ndarray:
        """wrap(theta - direction) (n, T + 1): 0 is straight up the gradient, > 0 anticlockwise of it."""
        return wrap(self.theta - self.direction[:, None])


def rollout(policy: Policy, env_id: str, episodes: int = 100, seed: int = EVAL_SEED, beats: int | None = None,
            **env_kwargs) -> Episodes:
    """Run ``episodes`` seeded episodes of ``policy`` in one native vector env (see the module doc)."""
    import time

    if beats is not None:
        env_kwargs["max_beats"] = beats
    env = gym.make_vec(env_id, num_envs=episodes, vectorization_mode="vector_entry_point", **env_kwargs)
    T = env.unwrapped.engine.max_beats
    obs, info = env.reset(seed=seed)
    com = np.full((episodes, T + 1, 2), np.nan)
    theta = np.full((episodes, T + 1), np.nan)
    action = np.zeros((episodes, T))
    reward = np.zeros((episodes, T))
    length = np.full(episodes, T, dtype=np.int64)
    diverged = np.zeros(episodes, dtype=bool)
    com[:, 0], theta[:, 0] = info["com"], info["theta"]
    direction = np.asarray(info["direction"], dtype=float).copy()
    alive = np.ones(episodes, dtype=bool)
    policy.reset(episodes)
    t0 = time.perf_counter()
    for t in range(T):
        a = policy.act_batch(obs, info)
        obs, r, term, trunc, info = env.step(a)
        action[alive, t] = a[alive, 0]
        reward[alive, t] = r[alive]
        com[alive, t + 1] = info["com"][alive]
        theta[alive, t + 1] = info["theta"][alive]
        diverged[alive] |= info["diverged"][alive]
        ended = alive & (term | trunc)
        length[ended] = t + 1
        alive &= ~ended
        if not alive.any():
            break
    wall = time.perf_counter() - t0
    env.close()
    return Episodes(policy.name, env_id, seed, com, theta, action, reward, direction, length, diverged, wall)


def t_quantile_975(df: int) -> float:
    """Student's t 97.5 % quantile (Cornish-Fisher expansion in 1/df; within 1e-4 for df >= 10)."""
    z = 1.959963984540054
    return z + (z ** 3 + z) / (4 * df) + (5 * z ** 5 + 16 * z ** 3 + 3 * z) / (96 * df ** 2) \
        + (3 * z ** 7 + 19 * z ** 5 + 17 * z ** 3 - 15 * z) / (384 * df ** 3)


def mean_ci(x) -> tuple[float, float]:
    """Mean and the half-width of its 95 % confidence interval (Student's t)."""
    x = np.asarray(x, dtype=float)
    n = len(x)
    if n < 2:
        return float(x.mean()), float("nan")
    return float(x.mean()), float(t_quantile_975(n - 1) * x.std(ddof=1) / math.sqrt(n))
