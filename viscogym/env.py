"""Gymnasium environment of one beating flagellum steering by its mean spontaneous curvature.

The batched engine :class:`SwimmerBatch` is shared by :class:`ViscotaxisEnv` (batch of one) and by
the native vector environment (:mod:`viscogym.vector_env`), so that both produce the same numbers
bit for bit. Units: L = 1, tau = 1 (one step is one beat), eta in eta0, angles in radians.
"""
from __future__ import annotations

import math
import time
from typing import Any, Sequence

import gymnasium as gym
import numpy as np
from numba import njit
from gymnasium import spaces
from gymnasium.utils import seeding

from .params import FIELD_KINDS
from .recording import BOND_STRAIN, OK, STATUS_REASONS, STRAIN_LIMIT
from .scene import Env as EnvSection
from .scene import Scene, load_scene
from .simulate import Samples, Swimmers

LOG_ETA_BOUND = 20.0
"""The observed ln(eta / eta0) is clipped to [-LOG_ETA_BOUND, LOG_ETA_BOUND] (finite Box bounds)."""

RENDER_FPS = 10
"""Frames per second of rendered videos: one frame per beat."""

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
    """ln(eta / eta0) at points xy (B, 2) in the fields fpar (B, 4) of :mod:`viscogym.fields`.

    The numpy twin of ``fields.viscosity_at``; the comoving field is 1 at the swimmer's own centre,
    so its ln eta there is 0.
    """
    if kind in (FIELD_KINDS["uniform"], FIELD_KINDS["comoving"]):
        return np.zeros(xy.shape[0])
    s = xy[:, 0] * fpar[:, 1] + xy[:, 1] * fpar[:, 2]
    if kind == FIELD_KINDS["linear"]:
        return np.log(np.maximum(fpar[:, 3], 1.0 + fpar[:, 0] * s))
    return fpar[:, 0] * s


def _reason(code: int) -> str:
    if code == OK:
        return "non-finite sample"
    reason = STATUS_REASONS.get(code, f"status {code}")
    if code == BOND_STRAIN:
        reason += f" ({STRAIN_LIMIT:.0%} of b)"
    return reason


def _option_rows(options: dict | None, num: int) -> list[dict]:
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
def _log_eta_at(kind, fpar, x, y):
    """ln(eta / eta0) at the point (x, y) (scalar twin of :func:`log_viscosity`)."""
    if kind == 0 or kind == 1:
        return 0.0
    s = x * fpar[1] + y * fpar[2]
    if kind == 2:
        return math.log(max(fpar[3], 1.0 + fpar[0] * s))
    return fpar[0] * s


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
        le = _log_eta_at(kind, fpar[i], cx, cy)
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
class Renderer:
    """Frames of one flagellum: the viscosity field (colour, contours of ln eta every 0.1), the
    centre-of-mass trail (red) and the flagellum (black, head bead 0 dark red), in a square view
    ``view`` L wide centred on the swimmer; a 1 L scale bar at the bottom left. Plain numpy."""

    CONTOUR = 0.1      # ln eta spacing of the contour lines
    LOG_ETA_SPAN = 1.5  # colour scale covers ln eta in [-span, span]

    def __init__(self, size: int = 400, view: float = 4.0):
        import matplotlib

        if size < 64 or size % 2:
            raise ValueError(f"render_size = {size}: must be an even number >= 64 (video encoders need even sizes)")
        self.size, self.view = size, view
        self.scale = size / view  # pixels per L
        lut = matplotlib.colormaps["RdYlBu_r"](np.linspace(0.0, 1.0, 256))[:, :3]
        self.lut = (255 * (0.55 * lut + 0.45)).astype(np.uint8)   # pale, so the flagellum stands out
        c = (np.arange(size) + 0.5 - size / 2) / self.scale
        self.dx = c[None, :]
        self.dy = -c[:, None]

    def frame(self, kind: int, fpar: np.ndarray, pos: np.ndarray, trail: Sequence[np.ndarray]) -> np.ndarray:
        centre = pos.mean(axis=0)
        log_eta = self._log_eta(kind, fpar, centre)
        idx = np.clip((log_eta / self.LOG_ETA_SPAN + 1.0) * 127.5, 0, 255).astype(np.intp)
        img = self.lut[idx]
        if np.ndim(log_eta) == 2:
            band = np.floor(log_eta / self.CONTOUR)
            edge = np.zeros(band.shape, dtype=bool)
            edge[:, 1:] |= band[:, 1:] != band[:, :-1]
            edge[1:, :] |= band[1:, :] != band[:-1, :]
            img[edge] = (0.8 * img[edge]).astype(np.uint8)
        else:
            img = np.broadcast_to(img, (self.size, self.size, 3)).copy()
        if len(trail) > 1:
            self._polyline(img, self._pixels(np.asarray(trail), centre), 1.0, (200, 30, 30))
        self._polyline(img, self._pixels(pos, centre), 2.2, (15, 15, 15))
        self._polyline(img, self._pixels(pos[:1], centre), 4.0, (140, 0, 0))
        x0, y0 = self.size * 0.05, self.size * 0.95
        self._polyline(img, np.array([[x0, y0], [x0 + self.scale, y0]]), 1.5, (0, 0, 0))
        return img

    def _log_eta(self, kind, fpar, centre):
        alpha, dx, dy, floor = fpar
        if kind == FIELD_KINDS["uniform"]:
            return np.float64(0.0)  # one colour
        rel = self.dx * dx + self.dy * dy           # (r - centre) . d
        if kind == FIELD_KINDS["comoving"]:
            return np.log(np.maximum(1e-6, 1.0 + alpha * rel))
        s = rel + centre[0] * dx + centre[1] * dy
        if kind == FIELD_KINDS["linear"]:
            return np.log(np.maximum(floor, 1.0 + alpha * s))
        return alpha * s

    def _pixels(self, xy, centre):
        xy = np.atleast_2d(xy)
        return np.stack([(xy[:, 0] - centre[0]) * self.scale + self.size / 2,
                         self.size / 2 - (xy[:, 1] - centre[1]) * self.scale], axis=-1)

    def _polyline(self, img, pts, radius, colour):
        """Stamp disks of ``radius`` px along the polyline pts (P, 2) in pixel coordinates."""
        pts = pts[np.isfinite(pts).all(axis=1)]
        if len(pts) == 0:
            return
        if len(pts) > 1:
            seg = np.diff(pts, axis=0)
            n = np.maximum(1, np.ceil(np.hypot(seg[:, 0], seg[:, 1]) / 0.5)).astype(np.intp)
            which = np.repeat(np.arange(len(seg)), n)
            frac = (np.arange(n.sum()) - np.repeat(np.cumsum(n) - n, n)) / np.repeat(n, n)
            pts = np.concatenate([pts[which] + seg[which] * frac[:, None], pts[-1:]])
        r = int(math.ceil(radius))
        oy, ox = np.mgrid[-r:r + 1, -r:r + 1]
        disk = ox * ox + oy * oy <= radius * radius
        ox, oy = ox[disk], oy[disk]
        margin = r + 1
        inside = ((pts[:, 0] > -margin) & (pts[:, 0] < self.size + margin)
                  & (pts[:, 1] > -margin) & (pts[:, 1] < self.size + margin))
        pts = np.rint(pts[inside]).astype(np.intp)
        cols = (pts[:, None, 0] + ox[None, :]).ravel()
        rows = (pts[:, None, 1] + oy[None, :]).ravel()
        keep = (cols >= 0) & (cols < self.size) & (rows >= 0) & (rows < self.size)
        img[rows[keep], cols[keep]] = colour


# ---------------------------------------------------------------------------------- environment
class ViscotaxisEnv(gym.Env):
    r"""A beating flagellum that steers through a viscosity gradient by its mean curvature.

    ## Description

    A bead-spring flagellum of length L (N beads, resistive-force-theory drag, the model of Anand,
    Elgeti and Gompper, "Viscotaxis of beating flagella at surfaces") beats with period tau and
    swims with its head (bead 0) ahead. In a viscosity gradient a symmetric beat turns it towards
    higher viscosity (positive viscotaxis, Omega = Omega1 alpha cos theta). The agent sets the
    mean spontaneous curvature C0 of the beat, which adds a rotation of its own, and is rewarded
    for the viscosity it climbs. One step is one beat. The scene file (``envs/<scene>.toml``)
    defines the flagellum, the field, the integrator and the ``[env]`` keys below.

    | id                            | scene                        | field                                              |
    |-------------------------------|------------------------------|----------------------------------------------------|
    | `Viscotaxis-v0`               | `viscotaxis`                 | linear, eta = max(0.05, 1 + 0.4 y/L) eta0          |
    | `ViscotaxisRandomGradient-v0` | `viscotaxis-random-gradient` | the same along a direction drawn per episode       |
    | `ViscotaxisPaper-v0`          | `viscotaxis-paper`           | the paper's comoving gradient, alpha = 0.4, N = 50 |

    ## Action Space

    `Box(-1, 1, (1,), float32)`: the mean spontaneous curvature C0 L = `c0_max` * clip(action, -1, 1),
    held for the whole beat. C0 < 0 turns the swimmer anticlockwise.

    ## Observation Space

    `Box(float32)` of shape `(3,)`:

    | Num | Observation                                   | Min  | Max | Unit   |
    |-----|-----------------------------------------------|------|-----|--------|
    | 0   | cos theta                                     | -1   | 1   |        |
    | 1   | sin theta                                     | -1   | 1   |        |
    | 2   | ln(eta(r_cm) / eta0), with optional noise     | -20  | 20  |        |

    theta is the polarity angle (from bead N-1 to bead 0, anticlockwise from +x) averaged over the
    beat just finished; r_cm is the centre of mass at the end of that beat. With
    `sensing_noise` = sigma > 0 the observed eta is multiplied by exp(sigma xi), xi standard
    normal from the environment's generator (log-normal noise); reward and termination use the
    true eta. In the comoving field of `ViscotaxisPaper-v0`, eta at the centre is eta0 by
    definition, so component 2 is 0 (plus noise).

    ## Rewards

    ln eta(r_cm) at the end of the beat minus ln eta(r_cm) at its start: the episode return is
    ln(eta_final / eta_start). It is 0 in the comoving field (the paper scene is a benchmark).

    ## Starting State

    A straight rod with its centre at (`initial.x`, `initial.y`) (y0 = 0: eta = eta0) and
    polarity angle theta uniform in [-pi, pi) (`random_theta`; else `initial.theta`); with
    `random_direction` the gradient direction is uniform in [-pi, pi). Both come from the
    environment's generator (seeded by `reset(seed=...)`). `reset(options={"theta": ...,
    "position": (x, y), "direction": ...})` sets the start exactly. The straight rod is not a
    beating shape, so `reset` runs one warm-up beat with C0 = 0 (not counted in `beat`); the
    first observation is the average over that beat.

    ## Episode End

    1. Termination: `target_eta` is set and eta(r_cm) >= `target_eta`.
    2. Truncation: `max_beats` beats (200 by default) have been stepped.
    3. Truncation: the simulation failed (Newton failure, torn bond, non-finite numbers). The
       observation is then the last valid one, the reward 0, and `info["diverged"]` is True with
       the cause in `info["reason"]`. No observation is ever NaN.

    ## Information

    `info` holds `com` (centre of mass at the end of the beat, L), `theta` (beat-averaged,
    unwrapped, rad), `eta` (true eta(r_cm) / eta0), `beat` (steps since reset), `direction`
    (gradient direction, rad from +x), `substeps` (backward-Euler substeps the implicit integrator
    took in this beat where a full step did not converge: a hint to raise `steps_per_beat`; the
    integrator's SubdividedStepWarning is not emitted by the environments), `diverged` (bool)
    and, when diverged, `reason`.

    ## Arguments

    ```python
    import gymnasium as gym
    import viscogym
    env = gym.make("Viscotaxis-v0", c0_max=0.2, sensing_noise=0.1, overrides={"field.alpha": 0.2})
    ```

    | Argument          | Default        | Description                                                       |
    |-------------------|----------------|-------------------------------------------------------------------|
    | `scene`           | (per id)       | shipped scene name, path to a scene TOML, or a `Scene`            |
    | `overrides`       | None           | `{"section.key": value}` or `["section.key=value"]` scene overrides |
    | `render_mode`     | None           | None or `"rgb_array"`                                             |
    | `render_size`     | 400            | frame width = height in pixels (even)                             |
    | `c0_max`          | 0.3            | C0 L at action +1 (`env.c0_max`)                                  |
    | `max_beats`       | 200            | truncation (`env.max_beats`)                                      |
    | `target_eta`      | None           | eta / eta0 that terminates (`env.target_eta`)                     |
    | `random_theta`    | True           | random start angle (`env.random_theta`)                           |
    | `random_direction`| False (*)      | random gradient direction (`env.random_direction`)                |
    | `sensing_noise`   | 0              | sigma of the log-normal noise on the observed eta                 |
    | `beads`           | (scene)        | N (`flagellum.beads`)                                             |
    | `alpha`           | (scene)        | field gradient (`field.alpha`)                                    |
    | `steps_per_beat`  | (integrator)   | time steps per beat (`integrator.steps_per_beat`)                 |

    (*) True for `ViscotaxisRandomGradient-v0`. The keyword shortcuts win over `overrides`.
    `flagellum.c0` of the scene is not used: C0 comes from the action.

    ## Vector environment

    `gym.make_vec(id, num_envs=n)` returns the native :class:`viscogym.vector_env.ViscotaxisVectorEnv`,
    which steps all n swimmers in one compiled call; `reset(seed=s)` seeds env i with s + i, so
    env i reproduces `gym.make(id).reset(seed=s + i)` bit for bit.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": RENDER_FPS}

    def __init__(self, scene: str | Scene = "viscotaxis", render_mode: str | None = None,
                 overrides=None, render_size: int = 400, **kwargs):
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode = {render_mode!r}: allowed {self.metadata['render_modes']} or None")
        self.scene = build_scene(scene, overrides, **kwargs)
        self.render_mode = render_mode
        self.action_space = action_space()
        self.observation_space = observation_space()
        self._batch = SwimmerBatch(self.scene, 1, keep_trails=render_mode is not None)
        self._renderer = Renderer(render_size) if render_mode is not None else None
        self._idx = np.zeros(1, dtype=np.intp)

    @property
    def swimmers(self) -> Swimmers:
        """The physics state (a batch of one)."""
        return self._batch.sw

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        batch = self._batch
        batch.rngs[0] = self.np_random
        batch.begin_reset(self._idx, _option_rows(options, 1))
        batch.finish_reset(self._idx, batch.advance())
        return batch.obs[0].copy(), batch.info(0)

    def step(self, action):
        batch = self._batch
        if batch.rngs[0] is None:
            raise gym.error.ResetNeeded("ViscotaxisEnv: call reset() before step()")
        batch.set_actions(self._idx, action)
        reward, terminated, truncated = batch.finish_step(self._idx, batch.advance())
        return batch.obs[0].copy(), float(reward[0]), bool(terminated[0]), bool(truncated[0]), batch.info(0)

    def render(self):
        if self.render_mode is None:
            gym.logger.warn("ViscotaxisEnv.render() called without a render_mode; "
                            "create the env with render_mode='rgb_array'")
            return None
        batch = self._batch
        return self._renderer.frame(batch.kind, batch.sw.fpar[0], batch.sw.pos[0], batch.trails[0])
