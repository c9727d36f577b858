"""The episode engine shared by the single env, the native vector env and the SB3 adapter.

:class:`EpisodeEngine` runs n swimmers of one scene as n episodes (resets, actions, one beat per
step, observations, rewards, divergence) on one :class:`~viscogym.simulation.Swimmers` batch, so
that :class:`~viscogym.envs.env.ViscotaxisEnv` (n = 1), :class:`~viscogym.envs.vector_env.ViscotaxisVectorEnv`
and :class:`~viscogym.envs.sb3_adapter.SB3VecEnv` give the same numbers bit for bit: the reset
and step sequences are written here once. Units: L = 1, tau = 1 (one step is one beat), eta in
eta0, angles in radians.
"""
from __future__ import annotations

import math
import time
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding

from viscogym.simulation import Samples, Scene, SceneError, load_scene
from viscogym.simulation.landscapes import grid_origin
from viscogym.analysis.measure import steps_for_tolerance
from viscogym.simulation.orientation import make_swimmers
from viscogym.simulation.scene import POSITION_LIMIT, one_line, start_log_eta_error
from viscogym.simulation.scene import Env as EnvSection
from viscogym.simulation.tolerance import tolerance_met
from viscogym.envs.observations import OBSERVATIONS

OPTION_LIMITS = {"theta": 100.0, "direction": 100.0, "position": POSITION_LIMIT}
"""Largest |value| of each reset option (rad, rad, L)."""

SHORTCUTS: dict[str, str] = {
    "beads": "flagellum.beads",
    "alpha": "field.alpha",
    "steps_per_beat": "integrator.steps_per_beat",
    "model": "model.kind",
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


def check_seed(seed, what: str = "seed") -> int | None:
    """A seed as a Python int (numpy integers included), or None; anything else is refused."""
    if seed is None:
        return None
    if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer)):
        raise TypeError(f"{what} = {one_line(seed)}: expected a non-negative integer or None")
    if seed < 0:
        raise ValueError(f"{what} = {seed}: must be >= 0")
    return int(seed)


def check_count(value, what: str, low: int, high: int) -> int:
    """An integer argument (numpy integers included, booleans not) within [low, high]."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise TypeError(f"{what} = {one_line(value)}: expected an integer in [{low}, {high}]")
    if not low <= value <= high:
        raise ValueError(f"{what} = {value}: must be in [{low}, {high}]")
    return int(value)


def check_render(render_mode, render_size, modes) -> None:
    """render_mode None or one of ``modes``; render_size an even integer in [64, 4096] pixels."""
    if render_mode is not None and not (isinstance(render_mode, str) and render_mode in modes):
        raise ValueError(f"render_mode = {one_line(render_mode)}: allowed {modes} or None")
    if check_count(render_size, "render_size", 64, 4096) % 2:
        raise ValueError(f"render_size = {render_size}: must be even (video encoders need even sizes)")


def real_actions(actions, num: int) -> np.ndarray:
    """``actions`` as ``num`` finite float64 numbers (any shape holding exactly ``num`` of them)."""
    try:
        a = np.asarray(actions)
    except (TypeError, ValueError, OverflowError):    # ragged nesting and the like
        a = None
    if a is None or a.dtype.kind not in "iuf":
        raise ValueError(f"actions must be real numbers, got {one_line(actions)}")
    if a.size != num:
        raise ValueError(f"actions of shape {a.shape}: expected {num} number(s), one per environment")
    a = a.astype(np.float64).reshape(num)
    if not np.isfinite(a).all():
        raise ValueError(f"actions must be finite, got {one_line(a)}")
    return a


START_TOP_DISTANCE = 4.0
"""L: a landscape episode starts at least this far from every grid node of its top region (4 body
lengths, about one patch width; a landscape that does not allow it is replaced at the reset)."""
START_TOP_TRIES = 1000
"""New landscapes drawn at most per reset to meet START_TOP_DISTANCE."""


def top_distance(grid: np.ndarray, spacing: float, periodic: bool, log_top: float, xy) -> float:
    """Distance (L) from the point xy to the nearest node of ``grid`` (ln eta, centred on the
    origin) where ln eta >= log_top; with ``periodic``, to the nearest image of that node."""
    x0, y0 = grid_origin(grid.shape, spacing)
    rows, cols = np.nonzero(grid >= log_top)
    dx = x0 + cols * spacing - xy[0]
    dy = y0 + rows * spacing - xy[1]
    if periodic:
        px, py = grid.shape[1] * spacing, grid.shape[0] * spacing
        dx -= px * np.round(dx / px)
        dy -= py * np.round(dy / py)
    return float(np.sqrt(dx * dx + dy * dy).min()) if rows.size else math.inf


def action_space() -> spaces.Box:
    """The normalised mean spontaneous curvature C0 L / c0_max."""
    return spaces.Box(-1.0, 1.0, shape=(1,), dtype=np.float32)


def option_rows(options: dict | None, num: int) -> list[dict]:
    """Per-env reset options from one dict whose values are scalars (all envs) or per-env sequences."""
    if options is None:
        return [{} for _ in range(num)]
    if not isinstance(options, dict):
        raise ValueError(f"reset options = {one_line(options)}: expected a dict with keys {', '.join(RESET_OPTIONS)}")
    unknown = sorted(map(one_line, set(options) - set(RESET_OPTIONS)))
    if unknown:
        raise ValueError(f"reset options {', '.join(unknown)}: unknown; allowed: {', '.join(RESET_OPTIONS)}")
    rows = [{} for _ in range(num)]
    for key, value in options.items():
        if value is None:
            continue
        try:
            arr = np.asarray(value)
        except (TypeError, ValueError, OverflowError):    # ragged nesting and the like
            arr = np.asarray(None)
        if arr.dtype.kind not in "iuf":                   # no strings, booleans, complex or objects
            raise ValueError(f"reset option {key!r} = {one_line(value)}: expected real numbers")
        arr = arr.astype(float)
        single = (2,) if key == "position" else ()
        per_env = arr.shape == (num, *single)
        if arr.shape != single and not per_env:
            what = "(x, y)" if key == "position" else "a number"
            raise ValueError(f"reset option {key!r} = {one_line(value)}: expected {what}, or one per environment "
                             f"(shape {(num, *single)})")
        limit = OPTION_LIMITS[key]
        if not np.all(np.isfinite(arr)) or np.any(np.abs(arr) > limit):
            raise ValueError(f"reset option {key!r} = {one_line(value)}: must be finite, within "
                             f"[-{limit:g}, {limit:g}]")
        for i in range(num):
            rows[i][key] = arr[i] if per_env else arr
    return rows


class EpisodeEngine:
    """The episodes of ``num`` environments over one :class:`Swimmers` batch (one compiled call per beat).

    Each environment i has its own generator ``rngs[i]`` (start angle, gradient direction, sensing
    noise, in that order). :meth:`reset` starts new episodes: straight rods at the start, then one
    warm-up beat (C0 = 0) whose average is the first observation. :meth:`step` applies actions
    for one beat to some environments while others reset in the same compiled call (the vector
    env's autoreset). ``physics_seconds`` accumulates the wall time spent in ``Swimmers.advance``.
    """

    def __init__(self, scene: Scene, num: int, keep_trails: bool = False):
        self.scene, self.num = scene, num
        self.swimmers = make_swimmers(scene, batch=num, steps_for_tolerance=steps_for_tolerance)
        env = scene.env
        self.c0_max, self.max_beats, self.noise = env.c0_max, env.max_beats, env.sensing_noise
        self.log_target = None if env.target_eta is None else math.log(env.target_eta)
        self.log_bottom = -math.inf if env.min_eta is None else math.log(env.min_eta)
        self._check_target_above_the_start()
        self.rngs: list[np.random.Generator | None] = [None] * num
        self._seeded = False        # every env has a generator (checked once, not at every step)
        self.observation = OBSERVATIONS[env.observation]
        self.obs = np.zeros((num, self.observation.space().shape[0]), dtype=np.float32)
        self.action = np.zeros(num)     # the last action applied, clipped to [-1, 1]
        self.log_eta = np.zeros(num)
        self.com = np.zeros((num, 2))
        self.theta = np.zeros(num)
        self.direction = np.full(num, scene.field.direction)
        self.log_top = np.full(num, np.inf)     # ln eta of the landscape's top region (grid fields)
        if env.top_region is not None:
            self.log_top[:] = self._top(self.swimmers.field.grids[0])
        self.beat = np.zeros(num, dtype=np.int64)
        self.diverged = np.zeros(num, dtype=bool)
        self.reasons: list[str | None] = [None] * num
        self.pending = np.zeros(num, dtype=bool)  # a reset whose warm-up beat failed (reason in reasons)
        self.start_theta = np.zeros(num)
        self.start_com = np.zeros((num, 2))
        self.trails: list[list[np.ndarray]] | None = [[] for _ in range(num)] if keep_trails else None
        self.substeps = np.zeros(num, dtype=np.int64)  # backward-Euler substeps in the last beat
        self.physics_seconds = 0.0
        self.physics_calls = 0
        self._none = np.zeros(0, dtype=np.intp)

    # -- seeding ------------------------------------------------------------------------------
    def seed(self, i: int, seed: int | None) -> None:
        """Seed env i (a new generator from ``seed``); unseeded, keep the running generator."""
        if seed is not None or self.rngs[i] is None:
            self.rngs[i], _ = seeding.np_random(seed)

    def require_seeded(self, who: str) -> None:
        if self._seeded:                      # a generator is never taken away again
            return
        self._seeded = all(r is not None for r in self.rngs)
        if not self._seeded:
            raise gym.error.ResetNeeded(f"{who}: call reset() (of every sub-environment) before step()")

    # -- the two operations -------------------------------------------------------------------
    def _check_target_above_the_start(self) -> None:
        """An env.target_eta at or below eta at the start would end every episode after its first
        beat: refused where the start's eta is known (every field but a grid; a fixed gradient
        direction, or a start at the origin)."""
        scene = self.scene
        x, y = scene.initial.x, scene.initial.y
        if self.log_target is None or scene.field.kind == "grid" or (scene.env.random_direction and (x or y)):
            return
        start = float(self.swimmers.log_viscosity(np.array([[x, y]]), [0])[0])
        if start >= self.log_target:
            raise SceneError(f"env.target_eta = {scene.env.target_eta:g}: at or below eta / eta0 = {math.exp(start):.4g} "
                             f"at the start ({x:g}, {y:g}), so every episode would end after its first beat; allowed: "
                             f"> {math.exp(start):.4g}")

    def reset(self, idx: np.ndarray, options: list[dict] | None = None) -> None:
        """New episodes in the envs idx (options[j] for idx[j]), warm-up beat included; the other
        envs keep their state. Observations in ``obs``, infos from :meth:`info`."""
        idx = np.asarray(idx, dtype=np.intp)
        self._begin_reset(idx, options or [{}] * len(idx))
        mask = None
        if len(idx) != self.num:
            mask = np.zeros(self.num, dtype=bool)
            mask[idx] = True
        self._finish_reset(idx, self._advance(mask))

    def step(self, step_idx: np.ndarray, actions, reset_idx: np.ndarray | None = None):
        """One beat: the envs step_idx apply ``actions`` (one per env of step_idx), the envs
        reset_idx start new episodes (their warm-up beat), all in one compiled call. Returns
        rewards, terminated, truncated over all ``num`` envs (0 / False outside step_idx)."""
        reset_idx = self._none if reset_idx is None else reset_idx
        if reset_idx.size:
            for i in reset_idx:
                self.seed(int(i), None)
            self._begin_reset(reset_idx, [{}] * reset_idx.size)
        self._set_actions(step_idx, actions)
        samples = self._advance(None)
        rewards = np.zeros(self.num)
        terminated = np.zeros(self.num, dtype=bool)
        truncated = np.zeros(self.num, dtype=bool)
        if reset_idx.size:
            self._finish_reset(reset_idx, samples)
        if step_idx.size:
            rewards[step_idx], terminated[step_idx], truncated[step_idx] = self._finish_step(step_idx, samples)
        return rewards, terminated, truncated

    # -- reset --------------------------------------------------------------------------------
    def _begin_reset(self, idx: np.ndarray, options: list[dict]) -> None:
        scene = self.scene
        thetas = np.empty(len(idx))
        dirs = np.empty(len(idx))
        xys = np.empty((len(idx), 2))
        noisy = scene.noise.rotational_diffusion > 0.0
        noise_seeds = [] if noisy else None
        landscape_seeds = []
        for j, i in enumerate(idx):
            rng, opt = self.rngs[i], options[j]
            if "theta" in opt:
                thetas[j] = float(opt["theta"])
            elif scene.env.random_theta:
                thetas[j] = rng.uniform(-math.pi, math.pi)
            else:
                thetas[j] = scene.initial.theta
            if "direction" in opt:
                if scene.field.kind in ("uniform", "grid"):
                    raise ValueError(f"reset option 'direction': a {scene.field.kind} field has no gradient "
                                     "direction; allowed: options theta and position")
                dirs[j] = float(opt["direction"])
            elif scene.env.random_direction:
                dirs[j] = rng.uniform(-math.pi, math.pi)
            else:
                dirs[j] = scene.field.direction
            xys[j] = opt["position"] if "position" in opt else (scene.initial.x, scene.initial.y)
            error = start_log_eta_error(scene.field, float(xys[j, 0]), float(xys[j, 1]), float(dirs[j]))
            if error:      # the start this reset would really use (its drawn direction included)
                raise ValueError(f"reset options: {error}")
            if noisy:      # the episode's noise stream, from the env's generator (noise-free: no draw)
                noise_seeds.append(int(rng.integers(2**63)))
            if scene.env.random_landscape:     # the episode's landscape, last (the draws above keep their order)
                landscape_seeds.append(int(rng.integers(2**63)))
        self.direction[idx] = dirs
        sw = self.swimmers
        sw.reset(thetas, xys, which=idx, seeds=noise_seeds)
        sw.set_direction(idx, self.direction[idx])
        if landscape_seeds:
            sw.set_landscape(idx, landscape_seeds)
            if scene.env.top_region is not None:
                self._start_away_from_top(idx, xys, [("position" in opt) for opt in options])
        sw.c0[idx] = 0.0
        self.beat[idx] = 0
        self.start_theta[idx] = thetas
        self.start_com[idx] = xys
        self.pending[idx] = False

    def _finish_reset(self, idx: np.ndarray, samples: Samples) -> None:
        """Observations of the warm-up beat (a failed warm-up beat reports the start and ends the
        episode at the next step)."""
        s = self.swimmers.beat_summary(samples, idx)
        ok = s["ok"]
        bad = ~ok
        theta, cos, sin, x, y, log_eta = s["theta"], s["cos"], s["sin"], s["x"], s["y"], s["log_eta"]
        if bad.any():
            failed = idx[bad]
            theta[bad] = self.start_theta[failed]
            x[bad], y[bad] = self.start_com[failed, 0], self.start_com[failed, 1]
            cos[bad], sin[bad] = np.cos(theta[bad]), np.sin(theta[bad])
            log_eta[bad] = self.swimmers.log_viscosity(self.start_com[failed], failed)
            self.pending[failed] = True
            for i in failed:
                self.reasons[i] = "warm-up beat: " + self._reason(int(i))
        self.diverged[idx] = bad
        start_log_eta = (self.swimmers.log_viscosity(self.start_com[idx], idx)
                         if self.observation.senses_the_path else None)
        self.action[idx] = 0.0
        noise = self.observation.draw_noise(self, idx)
        self._observe(idx, theta, x, y, log_eta)
        self.observation.write(self, idx, {"cos": cos, "sin": sin, "log_eta": log_eta}, samples,
                               (start_log_eta, self.start_theta[idx]), ok, noise)
        if self.trails is not None:
            for i in idx:
                self.trails[i] = [self.start_com[i].copy(), self.com[i].copy()]

    # -- step ---------------------------------------------------------------------------------
    def _set_actions(self, idx: np.ndarray, actions) -> None:
        """C0 L = c0_max * clip(action, -1, 1) for the envs idx (actions: one per env)."""
        c0 = self.swimmers.c0
        if self.num == 1 and isinstance(actions, np.ndarray) and actions.size == 1 and actions.dtype.kind in "iuf":
            a = float(actions.flat[0])      # the same IEEE operations as below, without the arrays
            if not math.isfinite(a):
                raise ValueError(f"actions must be finite, got {one_line(actions)}")
            self.action[0] = min(max(a, -1.0), 1.0)
            c0[0] = self.c0_max * self.action[0]
            return
        a = real_actions(actions, len(idx))
        self.action[idx] = np.minimum(np.maximum(a, -1.0), 1.0)
        c0[idx] = self.c0_max * self.action[idx]

    def _finish_step(self, idx: np.ndarray, samples: Samples):
        """Rewards, terminated and truncated (arrays over idx) of the beat just advanced."""
        noise = self.observation.draw_noise(self, idx)
        s = self.swimmers.beat_summary(samples, idx)
        ok = s["ok"] & ~self.pending[idx]
        self.beat[idx] += 1
        reward = np.where(ok, s["log_eta"] - self.log_eta[idx], 0.0)
        if self.log_target is None:
            terminated = np.zeros(len(idx), dtype=bool)
        else:
            terminated = ok & (s["log_eta"] >= self.log_target)
        terminated |= ok & (s["log_eta"] <= self.log_bottom)
        top = ok & (s["log_eta"] >= self.log_top[idx])
        reward += np.where(top, self.scene.env.top_bonus, 0.0)
        terminated |= top
        truncated = ~ok | (self.beat[idx] >= self.max_beats)
        self.diverged[idx] = ~ok
        for i in idx[~ok]:
            if not self.pending[i]:
                self.reasons[i] = self._reason(int(i))
        good = np.flatnonzero(ok)
        if good.size:
            before = self.log_eta[idx[good]], self.theta[idx[good]]      # the start of this beat
            self._observe(idx[good], *(s[k][good] for k in ("theta", "x", "y", "log_eta")))
            self.observation.write(self, idx[good], {k: s[k][good] for k in ("cos", "sin", "log_eta")}, samples,
                                   before, np.ones(good.size, bool), noise[good])
            if self.trails is not None:
                for i in idx[good]:
                    self.trails[i].append(self.com[i].copy())
        return reward, terminated, truncated

    def _observe(self, idx, theta, x, y, log_eta) -> None:
        """The state of the envs idx after a beat: heading (rad), centre (L) and ln eta there."""
        self.theta[idx] = theta
        self.com[idx, 0] = x
        self.com[idx, 1] = y
        self.log_eta[idx] = log_eta

    def _reason(self, i: int) -> str:
        sw = self.swimmers
        return "non-finite sample" if sw.status[i] == 0 else sw.failure_reason(i)

    # -- the beat -----------------------------------------------------------------------------
    def _advance(self, mask: np.ndarray | None) -> Samples:
        """One beat of every swimmer (or of those in the boolean mask) in one compiled call."""
        sw = self.swimmers
        before = sw.substeps.copy()
        t0 = time.perf_counter()
        try:
            samples = sw.advance(1, self.scene.run.samples_per_beat, raise_on_divergence=False, mask=mask,
                                 warn_substeps=False)
        finally:
            self.physics_seconds += time.perf_counter() - t0
            self.physics_calls += 1
        if mask is None:
            self.substeps = sw.substeps - before
        else:
            self.substeps[mask] = (sw.substeps - before)[mask]
        return samples

    def _start_away_from_top(self, idx: np.ndarray, xys: np.ndarray, placed: list[bool]) -> None:
        """The top level of each new landscape of the envs idx; a landscape whose top region lies
        within START_TOP_DISTANCE of the episode's start is replaced by a new one from the env's
        generator, until one does not (a start given by reset options is left as it is)."""
        sw, fld = self.swimmers, self.scene.field
        for j, i in enumerate(idx):
            for _ in range(START_TOP_TRIES):
                self.log_top[i] = self._top(sw.field.grids[i])
                if placed[j] or top_distance(sw.field.grids[i], fld.spacing, fld.boundary == "periodic",
                                             self.log_top[i], xys[j]) >= START_TOP_DISTANCE:
                    break
                sw.set_landscape([i], [int(self.rngs[i].integers(2**63))])
            else:
                raise ValueError(f"env.top_region = {self.scene.env.top_region}: {START_TOP_TRIES} landscapes in a "
                                 f"row had their top region within {START_TOP_DISTANCE:g} L of the start; allowed: a "
                                 "smaller env.top_region, or more field.patches")

    def _top(self, grid: np.ndarray) -> float:
        """ln eta above which a landscape's top region begins (env.top_region of its range below its highest node)."""
        hi, lo = float(grid.max()), float(grid.min())
        return hi - self.scene.env.top_region * (hi - lo)

    # -- info ---------------------------------------------------------------------------------
    def present_direction(self) -> np.ndarray:
        """The gradient direction of every env now (rad; it turns at field.rotation_rate)."""
        return self.direction + self.scene.field.rotation_rate * self.swimmers.t

    def info(self, i: int) -> dict[str, Any]:
        """The info dict of env i (see :class:`ViscotaxisEnv`)."""
        return self.info_list([i])[0]

    def info_list(self, idx) -> list[dict[str, Any]]:
        """The info dicts of the envs idx, each array read once for all of them (as Python
        numbers: one ``tolist`` per array, not a conversion per env)."""
        idx = np.asarray(idx, dtype=np.intp)
        com = self.com[idx]                      # a copy: the dicts do not see later beats
        theta, beat, substeps, diverged = (a[idx].tolist() for a in (self.theta, self.beat, self.substeps, self.diverged))
        eta = [math.exp(x) for x in self.log_eta[idx].tolist()]
        direction = self.present_direction()[idx].tolist()
        tolerance = self._tolerance_info()
        out = []
        for k, i in enumerate(idx.tolist()):
            d = {"com": com[k], "theta": theta[k], "eta": eta[k], "beat": beat[k], "direction": direction[k],
                 "substeps": substeps[k], "diverged": diverged[k]}
            if diverged[k]:
                d["reason"] = self.reasons[i]
            d.update(tolerance)
            out.append(d)
        return out

    def _tolerance_info(self) -> dict[str, Any]:
        """With integrator.tolerance: the pilot's error estimate at the steps per beat chosen, and
        whether it met the tolerance (False: the integrator runs at its finest step, MAX_STEPS)."""
        err = self.swimmers.tolerance_error
        if err is None:
            return {}
        return {"tolerance_error": float(err), "tolerance_met": tolerance_met(err, self.scene.integrator.tolerance)}

    def infos(self) -> dict[str, Any]:
        """The infos of all envs in gymnasium's vector layout (key -> array, ``_key`` -> mask)."""
        n = self.num
        everyone = np.ones(n, dtype=bool)
        out = {"com": self.com.copy(), "theta": self.theta.copy(), "eta": np.exp(self.log_eta),
               "beat": self.beat.copy(), "direction": self.present_direction(), "substeps": self.substeps.copy(),
               "diverged": self.diverged.copy()}
        for key, value in self._tolerance_info().items():
            out[key] = np.full(n, value)
        for key in list(out):
            out["_" + key] = everyone.copy()
        if self.diverged.any():
            reason = np.full(n, None, dtype=object)
            for i in np.flatnonzero(self.diverged):
                reason[i] = self.reasons[i]
            out["reason"], out["_reason"] = reason, self.diverged.copy()
        return out

    # -- rendering ----------------------------------------------------------------------------
    def frame(self, renderer, i: int) -> np.ndarray:
        """An rgb_array frame of env i drawn by ``renderer`` (:class:`~viscogym.envs.render.Renderer`)."""
        return renderer.frame(self.swimmers, i, self.trails[i])
