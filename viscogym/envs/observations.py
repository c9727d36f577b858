"""What an agent sees after each beat: one class per observation mode (``env.observation``).

An observation mode has a ``space()``, draws its sensing noise (``draw_noise``, called before the
beat's summary, from each env's own generator) and writes the observations of the envs it is given
(``write``) from the beat's summary and samples. The engine keeps the state (heading, centre, ln eta)
and calls the mode of its scene; adding a mode is a class here and its name in the scene's
``env.observation`` literal.

| mode         | values                                                                      | bounds          |
|--------------|-----------------------------------------------------------------------------|-----------------|
| `compass`    | cos theta, sin theta, ln(eta / eta0) (+ `sensing_noise` x N(0, 1))          | 1, 1, 20        |
| `egocentric` | 4 changes of ln eta since the beat's start at its quarters (per cent, noise per sample); the action applied; the body's turn over the beat (rad) | 50 %, 1, pi |
"""
from __future__ import annotations

import math

import numpy as np
from gymnasium import spaces

from viscogym.simulation.scene import LOG_ETA_RUN_LIMIT

LOG_ETA_BOUND = LOG_ETA_RUN_LIMIT
"""The observed ln(eta / eta0) is clipped to [-LOG_ETA_BOUND, LOG_ETA_BOUND] (finite Box bounds); a run
stops before any bead passes it, so the clip only bounds noise added to the sensed value."""
EGOCENTRIC_QUARTERS = 4
"""Sensing times per beat of the egocentric observation (at the ends of the beat's quarters)."""
EGOCENTRIC_SCALE = 100.0
"""The egocentric observation's changes of ln eta are in per cent (100 x the change of ln eta)."""
EGOCENTRIC_BOUND = 50.0
"""... clipped to +-50 % per beat (a swimmer in the shipped fields climbs about 2 % per beat)."""


class Compass:
    """(cos theta, sin theta, ln(eta / eta0)): the beat-averaged heading and the viscosity at the centre."""

    name = "compass"
    senses_the_path = False
    """Whether ``write`` needs ln eta at the start of the beat (the engine computes it only then)."""

    def space(self) -> spaces.Box:
        bound = np.array([1.0, 1.0, LOG_ETA_BOUND], dtype=np.float32)
        return spaces.Box(-bound, bound, dtype=np.float32)

    def draw_noise(self, engine, idx) -> np.ndarray:
        """One standard normal per env of idx and beat, from that env's generator (none without noise)."""
        if engine.noise > 0.0:
            return np.array([engine.rngs[i].standard_normal() for i in idx])
        return np.zeros(len(idx))

    def write(self, engine, idx, beat: dict, samples, before, ok, noise) -> None:
        """``beat``: the summary columns cos, sin, log_eta of the envs idx; ln eta carries
        ``sensing_noise`` x noise."""
        sensed = beat["log_eta"] + engine.noise * noise
        engine.obs[idx, 0] = beat["cos"]
        engine.obs[idx, 1] = beat["sin"]
        engine.obs[idx, 2] = np.clip(sensed, -LOG_ETA_BOUND, LOG_ETA_BOUND)


class Egocentric:
    """What a cell senses without a compass: how ln eta changed along the beat, what it did and how it turned."""

    name = "egocentric"
    senses_the_path = True

    def space(self) -> spaces.Box:
        bound = np.array([EGOCENTRIC_BOUND] * EGOCENTRIC_QUARTERS + [1.0, math.pi], dtype=np.float32)
        return spaces.Box(-bound, bound, dtype=np.float32)

    def draw_noise(self, engine, idx) -> np.ndarray:
        return np.zeros(len(idx))          # drawn per sample in write

    def write(self, engine, idx, beat: dict, samples, before, ok, noise) -> None:
        """ln eta at the centre at the end of each quarter of the beat minus ``before[0]`` (its value
        at the start; per cent, with ``sensing_noise`` per sample), the action applied, the turn of the
        beat-averaged angle from ``before[1]`` (rad); zeros where not ``ok``."""
        start_log_eta, start_theta = before
        sw = engine.swimmers
        spb = samples.samples_per_beat
        ends = np.array([(q + 1) * spb // EGOCENTRIC_QUARTERS - 1 for q in range(EGOCENTRIC_QUARTERS)])
        com = samples.com[np.asarray(idx)[:, None], ends]                          # (n, 4, 2), no copy of the rest
        rows = np.repeat(idx, EGOCENTRIC_QUARTERS)
        times = sw.t[idx, None] - 1.0 + (ends + 1.0) / spb                          # (n, 4), tau
        log_eta = sw.log_viscosity(com.reshape(-1, 2), rows, times.reshape(-1)).reshape(len(idx), EGOCENTRIC_QUARTERS)
        change = EGOCENTRIC_SCALE * (log_eta - np.asarray(start_log_eta)[:, None])
        if engine.noise > 0.0:
            change += EGOCENTRIC_SCALE * engine.noise * np.array(
                [engine.rngs[i].standard_normal(EGOCENTRIC_QUARTERS) for i in idx])
        turn = engine.theta[idx] - start_theta
        obs = np.concatenate([np.clip(change, -EGOCENTRIC_BOUND, EGOCENTRIC_BOUND), engine.action[idx, None],
                              np.clip(turn, -math.pi, math.pi)[:, None]], axis=1)
        engine.obs[idx] = np.where(np.asarray(ok)[:, None] & np.isfinite(obs), obs, 0.0)


OBSERVATIONS = {mode.name: mode for mode in (Compass(), Egocentric())}
"""Every observation mode by its name (``env.observation``)."""


def observation_space(kind: str = "compass") -> spaces.Box:
    """The float32 Box of observation mode ``kind`` (see the table of the module docstring)."""
    return OBSERVATIONS[kind].space()
