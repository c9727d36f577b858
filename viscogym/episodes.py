"""The batched episode engine shared by the single and the vector environments.

:class:`SwimmerBatch` runs n swimmers of one scene as n episodes (resets, actions, one beat per
step, observations, rewards, divergence), so that :class:`viscogym.env.ViscotaxisEnv` (n = 1) and
:class:`viscogym.vector_env.ViscotaxisVectorEnv` give the same numbers bit for bit. Units: L = 1,
tau = 1 (one step is one beat), eta in eta0, angles in radians.
"""
from __future__ import annotations

import math
import time
from typing import Any

import numpy as np
from numba import njit
from gymnasium import spaces
from gymnasium.utils import seeding

from .fields import log_viscosity_at, log_viscosity_points
from .recording import BOND_STRAIN, OK, STATUS_REASONS, STRAIN_LIMIT
from .scene import Env as EnvSection
from .scene import Scene, load_scene
from .simulate import Samples, Swimmers

LOG_ETA_BOUND = 20.0
"""The observed ln(eta / eta0) is clipped to [-LOG_ETA_BOUND, LOG_ETA_BOUND] (finite Box bounds)."""

SHORTCUTS: dict[str, str] = {
    "beads": "flagellum.beads",
    "alpha": "field.alpha",
    "steps_per_beat": "integrator.steps_per_beat",
    **{key: f"env.{key}" for key in EnvSection.model_fields},
}
"""Keyword arguments of the environments that are shortcuts for ``section.key`` scene overrides."""

RESET_OPTIONS = ("theta", "position", "direction")
"""Keys ``reset(options=...)`` accepts."""



def build_scene(scene: str | Scene = "viscotaxis", overrides=None, **kwargs) -> Scene:
    """The scene of an environment: a shipped scene name, a path or a :class:`Scene`, then
    ``overrides`` (dict or ``section.key=value`` strings), then the keyword shortcuts of
    :data:`SHORTCUTS` (``c0_max=0.2``, ``beads=30``, ...), which win."""
    unknown = sorted(set(kwargs) - set(SHORTCUTS))
    if unknown:
        raise TypeError(f"unknown environment argument(s) {', '.join(map(repr, unknown))}; "
                        f"allowed: scene, overrides, render_mode, render_size, {', '.join(SHORTCUTS)}")
    base = scene if isinstance(scene, Scene) else load_scene(scene)
    base = base.with_overrides(overrides)
    return base.with_overrides({SHORTCUTS[k]: v for k, v in kwargs.items()})


def observation_space() -> spaces.Box:
    """(cos theta, sin theta, ln(eta / eta0)) as float32."""
    bound = np.array([1.0, 1.0, LOG_ETA_BOUND], dtype=np.float32)
    return spaces.Box(-bound, bound, dtype=np.float32)


def action_space() -> spaces.Box:
    """The normalised mean spontaneous curvature C0 L / c0_max."""
    return spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)


def log_viscosity(kind: int, fpar: np.ndarray, xy: np.ndarray) -> np.ndarray:
    """ln(eta / eta0) at points xy (B, 2) in the fields fpar (B, 4) (:mod:`viscogym.fields`; the
    comoving field is 1 at the swimmer's own centre, so its ln eta there is 0)."""
    out = np.empty(xy.shape[0])
    log_viscosity_points(kind, np.ascontiguousarray(fpar, dtype=float), np.ascontiguousarray(xy, dtype=float), out)
    return out


def _reason(code: int) -> str:
    if code == OK:
        return "non-finite sample"
    reason = STATUS_REASONS.get(code, f"status {code}")
    if code == BOND_STRAIN:
        reason += f" ({STRAIN_LIMIT:.0%} of b)"
    return reason


def option_rows(options: dict | None, num: int) -> list[dict]:
    """Per-env reset options from one dict whose values are scalars (all envs) or per-env sequences."""
    if not options:
        return [{} for _ in range(num)]
    unknown = sorted(set(options) - set(RESET_OPTIONS))
    if unknown:
        raise ValueError(f"reset options {unknown}: unknown; allowed: {', '.join(RESET_OPTIONS)}")
    rows = [{} for _ in range(num)]
    for key, value in options.items():
        if value is None:
            continue
        arr = np.asarray(value, dtype=float)
        per_env = arr.ndim == (2 if key == "position" else 1)
        if per_env and arr.shape[0] != num:
            raise ValueError(f"reset option {key!r}: {arr.shape[0]} values for {num} environments")
        if key == "position" and arr.shape[-1] != 2:
            raise ValueError(f"reset option 'position' = {value!r}: expected (x, y)")
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"reset option {key!r} = {value!r}: must be finite")
        for i in range(num):
            rows[i][key] = arr[i] if per_env else arr
    return rows


@njit(cache=True)
def _beat_results(reset, idx, theta_s, com_s, status, fpar, kind, noise, sigma, has_target, log_target,
                  max_beats, start_theta, start_com, pending, theta, com, log_eta, obs, beat, diverged,
                  reward, terminated, truncated):
    """Turn one beat's samples of the envs idx into state, observations and step results, in place.

    reset: the beat was a reset's warm-up beat (a failure reports the start and sets pending);
    otherwise a step (reward, beat count, termination, truncation; pending counts as failed).
    Per env i = idx[j]: theta = mean of the beat's samples, com = the last sample, ln eta there;
    obs = (cos theta, sin theta, clip(ln eta + sigma noise[j])). Returns the number of failures.
    """
    n_s = theta_s.shape[1]
    failures = 0
    for j in range(idx.shape[0]):
        i = idx[j]
        acc = 0.0
        for k in range(n_s):
            acc += theta_s[i, k]
        th = acc / n_s
        cx = com_s[i, n_s - 1, 0]
        cy = com_s[i, n_s - 1, 1]
        ok = status[i] == 0 and math.isfinite(th + cx + cy)
        if reset:
            if not ok:
                th = start_theta[i]
                cx = start_com[i, 0]
                cy = start_com[i, 1]
                pending[i] = True
        else:
            ok = ok and not pending[i]
            beat[i] += 1
            terminated[j] = False
            reward[j] = 0.0
            truncated[j] = (not ok) or beat[i] >= max_beats
        diverged[i] = not ok
        if not ok:
            failures += 1
            if not reset:
                continue
        le = log_viscosity_at(kind, fpar[i], cx, cy)
        if not reset:
            reward[j] = le - log_eta[i]
            terminated[j] = has_target and le >= log_target
        theta[i] = th
        com[i, 0] = cx
        com[i, 1] = cy
        log_eta[i] = le
        sensed = le + sigma * noise[j]
        obs[i, 0] = math.cos(th)
        obs[i, 1] = math.sin(th)
        obs[i, 2] = min(max(sensed, -LOG_ETA_BOUND), LOG_ETA_BOUND)
    return failures


class SwimmerBatch:
    """The episodes of ``num`` environments over one :class:`Swimmers` batch (one compiled call per beat).

    Each environment i has its own generator ``rngs[i]`` (start angle, gradient direction, sensing
    noise, in that order). A reset puts straight rods at the start and then needs one beat of
    :meth:`advance` (the warm-up beat, C0 = 0) before :meth:`finish_reset`; a step sets C0 from
    the actions, advances one beat and :meth:`finish_step` turns the samples into observations.
    ``physics_seconds`` accumulates the wall time spent in ``Swimmers.advance``.
    """

    def __init__(self, scene: Scene, num: int, keep_trails: bool = False):
        self.scene, self.num = scene, num
        self.sw = Swimmers(scene, batch=num)
        self.kind = self.sw.phys.field_kind
        self.spb = scene.run.samples_per_beat
        env = scene.env
        self.c0_max, self.max_beats, self.noise = env.c0_max, env.max_beats, env.sensing_noise
        self.log_target = None if env.target_eta is None else math.log(env.target_eta)
        self.rngs: list[np.random.Generator | None] = [None] * num
        self.obs = np.zeros((num, 3), dtype=np.float32)
        self.log_eta = np.zeros(num)
        self.com = np.zeros((num, 2))
        self.theta = np.zeros(num)
        self.direction = np.full(num, scene.field.direction)
        self.beat = np.zeros(num, dtype=np.int64)
        self.diverged = np.zeros(num, dtype=bool)
        self.reasons: list[str | None] = [None] * num
        self.pending = np.zeros(num, dtype=bool)  # a reset whose warm-up beat failed (reason in reasons)
        self.start_theta = np.zeros(num)
        self.start_com = np.zeros((num, 2))
        self.trails: list[list[np.ndarray]] | None = [[] for _ in range(num)] if keep_trails else None
        self.substeps = np.zeros(num, dtype=np.int64)  # backward-Euler substeps in the last beat
        self._no_noise = np.zeros(num)
        self._scratch = np.zeros(num)
        self._scratch_bool = np.zeros(num, dtype=bool)
        self.physics_seconds = 0.0
        self.physics_calls = 0

    # -- seeding ------------------------------------------------------------------------------
    def seed(self, i: int, seed: int | None) -> None:
        """Seed env i (a new generator from ``seed``); unseeded, keep the running generator."""
        if seed is not None or self.rngs[i] is None:
            self.rngs[i], _ = seeding.np_random(seed)

    # -- reset --------------------------------------------------------------------------------
    def begin_reset(self, idx: np.ndarray, options: list[dict]) -> None:
        """Straight rods at the start of a new episode for the envs idx; options[j] for idx[j]."""
        scene = self.scene
        thetas = np.empty(len(idx))
        xys = np.empty((len(idx), 2))
        for j, i in enumerate(idx):
            rng, opt = self.rngs[i], options[j]
            if "theta" in opt:
                thetas[j] = float(opt["theta"])
            elif scene.env.random_theta:
                thetas[j] = rng.uniform(-math.pi, math.pi)
            else:
                thetas[j] = scene.initial.theta
            if "direction" in opt:
                self.direction[i] = float(opt["direction"])
            elif scene.env.random_direction:
                self.direction[i] = rng.uniform(-math.pi, math.pi)
            else:
                self.direction[i] = scene.field.direction
            xys[j] = opt["position"] if "position" in opt else (scene.initial.x, scene.initial.y)
        self.sw.reset(thetas, xys, which=idx)
        self.sw.fpar[idx, 1] = np.cos(self.direction[idx])
        self.sw.fpar[idx, 2] = np.sin(self.direction[idx])
        self.sw.c0[idx] = 0.0
        self.beat[idx] = 0
        self.start_theta[idx] = thetas
        self.start_com[idx] = xys
        self.pending[idx] = False

    def finish_reset(self, idx: np.ndarray, samples: Samples) -> None:
        """Observations of the warm-up beat for the envs idx (a failed warm-up beat reports the
        start and ends the episode at the next step)."""
        failures = self._results(True, idx, samples, None, None, None)
        if failures:
            for i in idx[self.diverged[idx]]:
                self.reasons[i] = "warm-up beat: " + _reason(int(self.sw.status[i]))
        if self.trails is not None:
            for i in idx:
                self.trails[i] = [self.start_com[i].copy(), self.com[i].copy()]

    # -- step ---------------------------------------------------------------------------------
    def set_actions(self, idx: np.ndarray, actions) -> None:
        """C0 L = c0_max * clip(action, -1, 1) for the envs idx (actions: one per env)."""
        if self.num == 1 and isinstance(actions, np.ndarray) and actions.size == 1:
            a = float(actions.flat[0])      # the same IEEE operations as below, without the arrays
            if not math.isfinite(a):
                raise ValueError(f"actions must be finite, got {actions}")
            self.sw.c0[0] = self.c0_max * min(max(a, -1.0), 1.0)
            return
        a = np.asarray(actions, dtype=np.float64).reshape(len(idx))
        if not np.isfinite(a).all():
            raise ValueError(f"actions must be finite, got {a}")
        self.sw.c0[idx] = self.c0_max * np.minimum(np.maximum(a, -1.0), 1.0)

    def finish_step(self, idx: np.ndarray, samples: Samples):
        """Rewards, terminated and truncated (arrays over idx) of the beat just advanced."""
        n = len(idx)
        reward, terminated, truncated = np.empty(n), np.empty(n, dtype=bool), np.empty(n, dtype=bool)
        failures = self._results(False, idx, samples, reward, terminated, truncated)
        if failures:
            for i in idx[self.diverged[idx]]:
                if not self.pending[i]:
                    self.reasons[i] = _reason(int(self.sw.status[i]))
        if self.trails is not None:
            for i in idx[~self.diverged[idx]]:
                self.trails[i].append(self.com[i].copy())
        return reward, terminated, truncated

    def _results(self, reset, idx, samples, reward, terminated, truncated) -> int:
        if self.noise > 0.0:  # one draw per env and beat, from that env's generator
            noise = np.array([self.rngs[i].standard_normal() for i in idx])
        else:
            noise = self._no_noise
        if reward is None:  # a reset: no step results
            reward, terminated, truncated = self._scratch, self._scratch_bool, self._scratch_bool
        return _beat_results(reset, idx, samples.theta, samples.com, self.sw.status, self.sw.fpar, self.kind,
                             noise, self.noise, self.log_target is not None,
                             0.0 if self.log_target is None else self.log_target, self.max_beats,
                             self.start_theta, self.start_com, self.pending, self.theta, self.com,
                             self.log_eta, self.obs, self.beat, self.diverged, reward, terminated, truncated)

    # -- the beat -----------------------------------------------------------------------------
    def advance(self, mask: np.ndarray | None = None) -> Samples:
        """One beat of every swimmer (or of those in the boolean mask) in one compiled call."""
        sw = self.sw
        before = sw.substeps.copy()
        t0 = time.perf_counter()
        try:
            samples = sw.advance(1, self.spb, raise_on_divergence=False, mask=mask, warn_substeps=False)
        finally:
            self.physics_seconds += time.perf_counter() - t0
            self.physics_calls += 1
        if mask is None:
            self.substeps = sw.substeps - before
        else:
            self.substeps[mask] = (sw.substeps - before)[mask]
        return samples

    # -- info ---------------------------------------------------------------------------------
    def info(self, i: int) -> dict[str, Any]:
        """The info dict of env i (see :class:`ViscotaxisEnv`)."""
        out = {"com": self.com[i].copy(), "theta": float(self.theta[i]),
               "eta": float(math.exp(self.log_eta[i])), "beat": int(self.beat[i]),
               "direction": float(self.direction[i]), "substeps": int(self.substeps[i]),
               "diverged": bool(self.diverged[i])}
        if self.diverged[i]:
            out["reason"] = self.reasons[i]
        return out

    def infos(self) -> dict[str, Any]:
        """The infos of all envs in gymnasium's vector layout (key -> array, ``_key`` -> mask)."""
        n = self.num
        everyone = np.ones(n, dtype=bool)
        out = {"com": self.com.copy(), "theta": self.theta.copy(), "eta": np.exp(self.log_eta),
               "beat": self.beat.copy(), "direction": self.direction.copy(), "substeps": self.substeps.copy(),
               "diverged": self.diverged.copy()}
        for key in list(out):
            out["_" + key] = everyone.copy()
        if self.diverged.any():
            reason = np.full(n, None, dtype=object)
            for i in np.flatnonzero(self.diverged):
                reason[i] = self.reasons[i]
            out["reason"], out["_reason"] = reason, self.diverged.copy()
        return out


# -------------------------------------------------------------------------------------- rendering
