"""Seeded evaluation episodes of a policy or a trained agent, and their metrics.

One call of :func:`rollout` runs ``episodes`` episodes at once, episode i with reset seed
``seed + i`` for every policy and agent:

- a hand-made :class:`~baselines.steering.Policy` acts on the native vector env,
  ``gym.make_vec(env_id, num_envs=episodes)`` reset with ``seed`` (sub-environment i: ``seed + i``,
  the vector env's convention), which reproduces ``gym.make(env_id).reset(seed=seed + i)`` with the
  same actions bit for bit;
- a trained :class:`~baselines.policies.SB3Agent` acts on the VecEnv of its training wrapper stack
  (:func:`baselines.wrappers.make_vec_env`: SB3VecEnv over the same native vector env, VecMonitor,
  the features, VecFrameStack), seeded with ``seed`` (sub-environment i: ``seed + i`` again).

Both run every episode for the env's ``max_beats`` beats (or until it ends) on the same engine, so
the episodes are the same; the metrics are recorded from the engine's infos and its float64
rewards (the SB3 adapter hands SB3 float32 rewards).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import gymnasium as gym
import numpy as np

import viscogym  # noqa: F401  (registers the environments)
from viscogym.utils.angles import wrap

from .policies import SB3Agent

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


class _Recorder:
    """The arrays of :class:`Episodes`, filled beat by beat while the episodes are alive."""

    def __init__(self, episodes: int, T: int, com0, theta0, direction):
        self.T = T
        self.com = np.full((episodes, T + 1, 2), np.nan)
        self.theta = np.full((episodes, T + 1), np.nan)
        self.action = np.zeros((episodes, T))
        self.reward = np.zeros((episodes, T))
        self.length = np.full(episodes, T, dtype=np.int64)
        self.diverged = np.zeros(episodes, dtype=bool)
        self.com[:, 0], self.theta[:, 0] = com0, theta0
        self.direction = np.asarray(direction, dtype=float).copy()
        self.alive = np.ones(episodes, dtype=bool)

    def beat(self, t: int, action, reward, com, theta, diverged, ended) -> bool:
        """Record beat t (the action taken, the env's reward, the infos after it); False once every
        episode has ended."""
        alive = self.alive
        self.action[alive, t] = np.asarray(action)[alive, 0]
        self.reward[alive, t] = np.asarray(reward)[alive]
        self.com[alive, t + 1] = np.asarray(com)[alive]
        self.theta[alive, t + 1] = np.asarray(theta)[alive]
        self.diverged[alive] |= np.asarray(diverged)[alive]
        ended = alive & ended
        self.length[ended] = t + 1
        alive &= ~ended
        return bool(alive.any())

    def episodes(self, name: str, env_id: str, seed: int, wall: float) -> Episodes:
        return Episodes(name, env_id, seed, self.com, self.theta, self.action, self.reward, self.direction,
                        self.length, self.diverged, wall)


def policy_env(policy, env_id: str, num_envs: int, **kwargs):
    """``gym.make_vec(env_id, num_envs, **kwargs)`` for a hand-made ``policy``: ValueError (the env
    closed) when the policy cannot read the env's observation."""
    env = gym.make_vec(env_id, num_envs=num_envs, **kwargs)
    try:
        policy.check_observation(env_id, env.unwrapped.scene.env.observation)
    except ValueError:
        env.close()
        raise
    return env


def rollout(policy, env_id: str, episodes: int = 100, seed: int = EVAL_SEED, beats: int | None = None,
            **env_kwargs) -> Episodes:
    """Run ``episodes`` seeded episodes of a :class:`~baselines.steering.Policy` in one native vector
    env, or of a :class:`~baselines.policies.SB3Agent` in its training wrapper stack (see the module
    doc)."""
    import time

    if beats is not None:
        env_kwargs["max_beats"] = beats
    if isinstance(policy, SB3Agent):
        return _rollout_agent(policy, env_id, episodes, seed, **env_kwargs)
    env = policy_env(policy, env_id, episodes, vectorization_mode="vector_entry_point", **env_kwargs)
    T = env.unwrapped.engine.max_beats
    obs, info = env.reset(seed=seed)
    rec = _Recorder(episodes, T, info["com"], info["theta"], info["direction"])
    policy.reset(episodes)
    t0 = time.perf_counter()
    for t in range(T):
        a = policy.act_batch(obs, info)
        obs, r, term, trunc, info = env.step(a)
        if not rec.beat(t, a, r, info["com"], info["theta"], info["diverged"], term | trunc):
            break
    wall = time.perf_counter() - t0
    env.close()
    return rec.episodes(policy.name, env_id, seed, wall)


class _RewardTap:
    """Keeps the float64 rewards of the engine's last step. The SB3 adapter returns them to SB3 as
    float32 (SB3's convention); the evaluation sums the env's own float64 rewards, as the native
    vector env returns them to the hand-made policies. It only reads: the step runs unchanged."""

    def __init__(self, engine):
        self._step = engine.step
        self.rewards = None
        engine.step = self

    def __call__(self, *args, **kwargs):
        out = self._step(*args, **kwargs)
        self.rewards = np.array(out[0], dtype=np.float64)
        return out


def _rollout_agent(agent: SB3Agent, env_id: str, episodes: int, seed: int, **env_kwargs) -> Episodes:
    """The episodes of a trained agent, through :meth:`SB3Agent.make_env` (the training wrapper stack).

    The VecEnv's ``step`` returns, for an episode that ended, the infos of its last beat and the
    first observation of the next episode (SB3's auto-reset); the next episodes are not recorded.
    """
    import time

    venv = agent.make_env(env_id, episodes, seed=seed, trained_env_kwargs=False, **env_kwargs)   # the task itself
    adapter = venv.unwrapped
    engine = adapter.engine
    tap = _RewardTap(engine)
    T = engine.max_beats
    obs = venv.reset()
    start = engine.infos()
    rec = _Recorder(episodes, T, start["com"], start["theta"], start["direction"])
    agent.reset()
    episode_start = np.ones(episodes, dtype=bool)
    t0 = time.perf_counter()
    for t in range(T):
        a = agent.predict(obs, episode_start)
        a = np.clip(np.asarray(a, dtype=np.float64).reshape(-1, 1), -1.0, 1.0).astype(np.float32)
        obs, _, dones, infos = venv.step(a)
        episode_start = dones
        com = np.array([info["com"] for info in infos])
        theta = np.array([info["theta"] for info in infos])
        diverged = np.array([info["diverged"] for info in infos])
        if not rec.beat(t, a, tap.rewards, com, theta, diverged, dones):
            break
    wall = time.perf_counter() - t0
    venv.close()
    return rec.episodes(agent.name, env_id, seed, wall)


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
