"""A hand-made policy for ViscotaxisLandscape-v0 (observation only), and the landscape's ceiling.

:class:`LandscapeClimbing` (``landscape``) climbs the local gradient of ln eta, estimated from the
observations alone, and escapes from the local maxima it finds, run-and-tumble style:

- **Dead reckoning.** The path starts at p = 0 at the reset observation and advances each beat by
  v(ln eta) (cos theta, sin theta), theta the observed beat-averaged heading and v the passive speed
  at the sensed viscosity (:func:`speed`, fitted to the physics: 0.146 L/beat at eta0, slower where
  eta is higher). The displacement of a beat lies along that beat's mean heading (0.0004 +- 0.009 rad
  measured).
- **Climbing.** A least-squares fit ln eta ~ c + g . p over the last ``window`` beats (a small ridge
  ``ridge`` for the directions the path has not spanned) estimates the local gradient g; the swimmer
  steers up it with the saturated law of :func:`baselines.steering.steer` (full rate beyond ``gain``
  rad of error).
- **Local maxima.** Turning takes ~1.5 L of radius (0.097 rad per beat at 0.146 L per beat), about
  a patch's width, so a climber does not settle on a hill top: it swims over it, turns back and
  circles it. It records every peak it passes (ln eta rose ``prominence`` from a trough, then fell
  ``drop`` below its maximum; the dead-reckoned position of that maximum). A peak passed is never the
  top region (reaching it ends the episode), so a climber that passes a peak within
  ``revisit_radius`` of one it passed before is circling a local maximum: it escapes, straight on in
  a fixed direction (its heading turned by ``escape_turn``; towards the start instead when it is more
  than ``home_radius`` from it: the patches lie within 12.8 L of the start), until ln eta has risen
  ``rise_to_climb`` above its lowest value since the escape began (another hill) or for at most
  ``escape_beats`` beats, then climbs again.
- **Time.** It counts the beats of the episode; no escape starts in the last ``reserve`` beats of
  ``max_beats``, and an escape under way then turns back into a climb (the return is the height at
  the end).

The parameters were tuned on reset seeds 500000.. (not the evaluation's 1000000..), mostly on a
kinematic surrogate of the env fitted to its physics (speed(ln eta), turn rate = -0.046 a_t
- 0.049 a_(t-1) + 0.022 x the cross-path gradient), then checked on the env itself: 64 episodes,
1.827 +- 0.270 (50 reached the top) against the surrogate's 1.710 (47; same top/no top in 89 % of
the episodes). On the surrogate (512 episodes) the escapes raise the return from 1.775 (climbing
alone, same gain and ridge) to 1.856; escaping from any stalled climb, or from every peak passed,
or away from where the path has been, did worse.

:func:`ceiling` is the per-episode upper bound ln(eta_max / eta_start) + 1 of any policy (privileged:
it reads the episode's landscape).
"""
from __future__ import annotations

import numpy as np

from .steering import Policy, heading, steer

SPEED_FIT = (-1.922, -0.0666, -0.0325)
"""ln v = c0 + c1 ln eta + c2 ln eta^2, v the passive speed in L per beat: fitted to 7,500 beats of
ViscotaxisLandscape-v0 (64 swimmers, piecewise constant random actions; residual 1.4 %): 0.146 at
eta0, 0.123 at ln eta = 1.5 (the beat's amplitude shrinks as Sp^4 grows with eta)."""


def speed(log_eta) -> np.ndarray:
    """Passive swimming speed (L per beat) at the sensed ln eta (:data:`SPEED_FIT`), clipped to |ln eta| <= 4."""
    x = np.clip(np.asarray(log_eta, dtype=np.float64), -4.0, 4.0)
    c0, c1, c2 = SPEED_FIT
    return np.exp(c0 + c1 * x + c2 * x * x)


CLIMB, ESCAPE = 0, 1


class LandscapeClimbing(Policy):
    """Local-gradient climbing with escapes from local maxima, from the observations only (see the
    module docstring)."""

    name = "landscape"

    def __init__(self, window: int = 10, gain: float = 0.15, ridge: float = 1e-4, prominence: float = 0.05,
                 drop: float = 0.02, revisit_radius: float = 4.0, escape_turn: float = 0.4, escape_beats: int = 40,
                 rise_to_climb: float = 0.05, home_radius: float = 14.0, reserve: int = 40, max_beats: int = 300,
                 peaks: int = 16):
        super().__init__()
        self.window, self.gain, self.ridge = int(window), float(gain), float(ridge)
        self.prominence, self.drop, self.revisit_radius = float(prominence), float(drop), float(revisit_radius)
        self.escape_turn, self.escape_beats, self.rise_to_climb = float(escape_turn), int(escape_beats), float(rise_to_climb)
        self.home_radius, self.reserve, self.max_beats = float(home_radius), int(reserve), int(max_beats)
        self.peaks, self.memory = int(peaks), self.window + 1

    def reset(self, num_envs: int = 1) -> None:
        super().reset(num_envs)
        n = self.num_envs
        self.beats = np.zeros(n, dtype=np.int64)      # observations seen this episode
        self.pos = np.zeros((n, 2))                    # dead-reckoned position of the last observation
        self.hist_pos = np.zeros((n, self.memory, 2))  # ring buffers of the last observations
        self.hist_eta = np.zeros((n, self.memory))
        self.mode = np.full(n, CLIMB)
        self.since = np.zeros(n, dtype=np.int64)       # beats in the present mode
        self.target = np.zeros(n)                      # heading of the present escape
        self.low = np.zeros(n)                         # lowest ln eta of the present escape
        self.trough = np.zeros(n)                      # lowest ln eta since the last peak
        self.best = np.full(n, -np.inf)                # highest ln eta since that trough, and where
        self.best_pos = np.zeros((n, 2))
        self.peak_pos = np.full((n, self.peaks, 2), np.inf)   # the peaks passed (ring buffer)
        self.npeaks = np.zeros(n, dtype=np.int64)
        self.escapes = np.zeros(n, dtype=np.int64)

    def reset_envs(self, mask) -> None:
        m = np.asarray(mask, dtype=bool)
        self.beats[m], self.pos[m], self.hist_pos[m], self.hist_eta[m] = 0, 0.0, 0.0, 0.0
        self.mode[m], self.since[m], self.target[m], self.low[m] = CLIMB, 0, 0.0, 0.0
        self.trough[m], self.best[m], self.best_pos[m] = 0.0, -np.inf, 0.0
        self.peak_pos[m], self.npeaks[m], self.escapes[m] = np.inf, 0, 0

    def _gradient(self) -> np.ndarray:
        """The least-squares gradient (n, 2) of ln eta over the last ``window`` observations."""
        n, k = self.num_envs, self.memory
        lags = np.arange(self.window)
        idx = (self.beats[:, None] - 1 - lags[None, :]) % k                      # newest first
        w = (lags[None, :] < self.beats[:, None]).astype(np.float64)
        rows = np.arange(n)[:, None]
        p = self.hist_pos[rows, idx]                                              # (n, W, 2)
        e = self.hist_eta[rows, idx]
        sw = np.maximum(w.sum(axis=1), 1.0)
        pm = (w[:, :, None] * p).sum(axis=1) / sw[:, None]
        em = (w * e).sum(axis=1) / sw
        dp = (p - pm[:, None, :]) * w[:, :, None]
        de = (e - em[:, None]) * w
        s = np.einsum("nwi,nwj->nij", dp, dp) + self.ridge * np.eye(2)[None]
        b = np.einsum("nwi,nw->ni", dp, de)
        return np.linalg.solve(s, b[:, :, None])[:, :, 0]

    def _act(self, obs, info):
        theta = heading(obs)
        eta = obs[:, 2].astype(np.float64)
        n = self.num_envs
        rows = np.arange(n)
        first = self.beats == 0
        if first.any():
            self.reset_envs(first)
        step = speed(eta)[:, None] * np.stack([np.cos(theta), np.sin(theta)], axis=1)
        self.pos = np.where(first[:, None], 0.0, self.pos + step)
        slot = self.beats % self.memory
        self.hist_pos[rows, slot] = self.pos
        self.hist_eta[rows, slot] = eta
        self.beats += 1
        self.since += 1
        left = self.max_beats - (self.beats - 1)                                  # beats still to go

        # peaks passed: ln eta rose `prominence` from a trough to a maximum, then fell `drop` below it
        self.trough = np.where(first, eta, self.trough)
        higher = eta > self.best
        self.best = np.where(higher, eta, self.best)
        self.best_pos = np.where(higher[:, None], self.pos, self.best_pos)
        passed = (self.best - self.trough >= self.prominence) & (eta < self.best - self.drop)
        revisit = np.zeros(n, dtype=bool)
        if passed.any():
            d = np.hypot(*(self.peak_pos - self.best_pos[:, None, :]).transpose(2, 0, 1))   # (n, peaks)
            revisit = passed & (d.min(axis=1) < self.revisit_radius)
            slot = self.npeaks % self.peaks
            new = np.flatnonzero(passed)
            self.peak_pos[new, slot[new]] = self.best_pos[new]
            self.npeaks += passed
            self.trough = np.where(passed, eta, self.trough)
            self.best = np.where(passed, eta, self.best)
            self.best_pos = np.where(passed[:, None], self.pos, self.best_pos)
        self.trough = np.minimum(self.trough, eta)
        low_since = eta <= self.trough                                            # a new trough: the maximum restarts
        self.best = np.where(low_since & ~passed, eta, self.best)
        self.best_pos = np.where((low_since & ~passed)[:, None], self.pos, self.best_pos)

        # a climber back at a peak it passed before is circling a local maximum: it escapes straight on
        start = (self.mode == CLIMB) & revisit & (left > self.reserve)
        if start.any():
            home = np.arctan2(-self.pos[:, 1], -self.pos[:, 0])
            far = np.hypot(self.pos[:, 0], self.pos[:, 1]) > self.home_radius
            self.target = np.where(start, np.where(far, home, theta + self.escape_turn), self.target)
            self.low = np.where(start, eta, self.low)
            self.mode[start] = ESCAPE
            self.since[start] = 0
            self.escapes += start
        # escapers climb again once ln eta rises again (another hill), after escape_beats, or near the end
        self.low = np.where(self.mode == ESCAPE, np.minimum(self.low, eta), self.low)
        done = (self.mode == ESCAPE) & ((eta - self.low > self.rise_to_climb) | (self.since >= self.escape_beats)
                                        | (left <= self.reserve))
        self.mode[done] = CLIMB
        self.since[done] = 0

        g = self._gradient()
        climb = steer(theta, np.arctan2(g[:, 1], g[:, 0]), self.gain)
        return np.where(self.mode == ESCAPE, steer(theta, self.target, self.gain), climb)


def ceiling(env_id: str, episodes: int, seed: int, beats: int | None = None) -> np.ndarray:
    """Per episode (reset seeds seed .. seed + episodes - 1), the upper bound ln(eta_max / eta_start) + 1
    of the return on ViscotaxisLandscape-v0: eta_max the highest node of the episode's landscape,
    eta_start the viscosity of the reset observation (the return counts from it), 1 the top bonus.

    The return is ln(eta_end / eta_start) plus the bonus if the top region is reached, which ends
    the episode at the first beat that ends inside it. Between the nodes the bicubic field can exceed
    its highest node (by at most 0.019 in ln eta, median 0.004, over the 200 landscapes of reset
    seeds 1000000..1000199), but the top region begins 0.20..0.34 (10 %, 90 % quantiles) below the
    highest node and a beat climbs at most ~0.07, so no episode ends above eta_max in practice: one
    that never reaches the top ends below the top region, one that does ends just inside it.
    Privileged: it reads the landscapes of the native vector env reset with ``seed`` (the episodes
    every policy plays)."""
    import gymnasium as gym

    import viscogym  # noqa: F401  (registers the environments)

    kwargs = {} if beats is None else {"max_beats": beats}
    env = gym.make_vec(env_id, num_envs=episodes, vectorization_mode="vector_entry_point", **kwargs)
    env.reset(seed=seed)
    engine = env.unwrapped.engine
    grids = engine.swimmers.field.grids
    top = np.array([float(np.max(grids[i])) for i in range(episodes)])
    start = engine.log_eta.copy()          # float64 ln eta of the reset observation, where the rewards start
    bonus = engine.scene.env.top_bonus
    env.close()
    return top - start + bonus
