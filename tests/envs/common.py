"""Helpers shared by the environment tests (not a test module)."""
import math

import numpy as np

from viscogym.registration import ENVIRONMENTS

IDS = list(ENVIRONMENTS)
FAST = {"max_beats": 6}           # short episodes keep the tests fast

# Viscotaxis-v0's field (envs/viscotaxis.toml), written out: eta / eta0 = exp(alpha y / L)
VISCOTAXIS_ALPHA = 0.4


def viscotaxis_log_eta(y):
    """ln(eta / eta0) of Viscotaxis-v0 at height y (L), independent of the package."""
    return VISCOTAXIS_ALPHA * np.asarray(y, dtype=float)


def actions(steps, num=None, seed=0):
    shape = (steps, 1) if num is None else (steps, num, 1)
    return np.random.default_rng(seed).uniform(-1, 1, shape).astype(np.float32)


def run_single(env, seed, acts):
    """Observations, rewards, terminated, truncated of a single env under NEXT_STEP-style resets
    (the step after a done resets the env instead of applying its action)."""
    obs, _ = env.reset(seed=seed)
    out = [(obs, 0.0, False, False)]
    again = False
    for a in acts:
        if again:
            obs, _ = env.reset()
            out.append((obs, 0.0, False, False))
            again = False
            continue
        obs, r, te, tr, _ = env.step(a)
        out.append((obs, r, te, tr))
        again = te or tr
    return out


ZERO = np.zeros(1, np.float32)
UP = math.pi / 2                  # the start angle straight up Viscotaxis-v0's gradient
