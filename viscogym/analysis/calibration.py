"""The orientation model's rates measured on the bead chain (``viscogym calibrate``).

:func:`calibrate` runs a scene's flagellum in the comoving gradient CALIBRATION_ALPHA at every node of
C0 L and of sigma = log10 Sp^4_eff, and :func:`fit_rates` reads Omega0, Omega1, v, phi and the start
turn from its beat-averaged angles and beat-end centres; the tables are kept by
:mod:`viscogym.simulation.rates`. Units: L, tau, rad.
"""
from __future__ import annotations

import math
import os
import time
from datetime import datetime, timezone
from typing import Callable

import numpy as np

from viscogym.analysis.fits import beat_average
from viscogym.physics.orientation import comoving_body_gradient
from viscogym.physics.params import RATE_NAMES
from viscogym.simulation.scene import Scene, validate_scene
from viscogym.simulation.swimmers import Swimmers

C0_NODES = np.linspace(-1.0, 1.0, 21)
SIGMA_NODES = np.linspace(0.0, 4.0, 17)          # Sp^4_eff from 1 to 1e4
CALIBRATION_ALPHA = 0.2                          # the comoving gradient Omega1 is measured in
CALIBRATION_STEPS = 384                          # implicit steps per beat (Omega1 within ~0.2 % of converged)
CALIBRATION_BEATS, CALIBRATION_TRANSIENT = 12, 2
CALIBRATION_ANGLES = 4                           # start angles per node: Omega1 from cos(theta) at all of them


def calibration_scene(scene: Scene, sigma: float, steps: int, beats: int, transient: int, alpha: float) -> Scene:
    """The bead chain of ``scene`` at Sp^4 = 10^sigma in the comoving gradient alpha along +y."""
    flagellum = {**scene.flagellum.model_dump(), "sp4": 10.0 ** sigma, "c0": 0.0}
    return validate_scene({"flagellum": flagellum,
                           "field": {"kind": "comoving", "alpha": alpha, "direction": math.pi / 2},
                           "integrator": {"kind": "implicit", "steps_per_beat": steps,
                                          "order": scene.bdf_order},
                           "run": {"beats": beats, "transient": transient, "samples_per_beat": 32}})


def fit_rates(theta_beats: np.ndarray, com_ends: np.ndarray, theta_start: np.ndarray, alpha: float,
              transient: int) -> tuple:
    """(Omega0, Omega1, v, phi, start turn) from the beat-averaged angles (A, K) and beat-end centres
    (A, K, 2) of A swimmers started as straight rods at the angles ``theta_start`` (A,), at one C0 in
    the comoving gradient alpha along +y (beats of tau = 1).

    Omega per beat regressed on the orientation model's (P x g) . e_z, g the body-averaged gradient
    (:func:`~viscogym.physics.orientation.comoving_body_gradient`) (least squares over the swimmers and beats after
    ``transient``); v and phi from the chord of each beat, corrected to the arc it subtends; the start
    turn is what the angle of beat 1 (t = 1.5 tau at its middle) has turned beyond 1.5 tau of Omega."""
    th = theta_beats[:, transient:]
    turn = np.diff(th, axis=1).ravel()
    between = 0.5 * (th[:, 1:] + th[:, :-1])                               # the angle between beats
    x = (comoving_body_gradient(alpha, np.sin(between)) * np.cos(between)).ravel()   # the model's (P x g) . e_z
    (omega0, omega1), *_ = np.linalg.lstsq(np.stack([np.ones_like(x), x], axis=1), turn, rcond=None)
    chord = np.diff(com_ends[:, transient:], axis=1)                       # beat k + 1 of each swimmer
    mid = th[:, 1:]
    delta = omega0 + omega1 * comoving_body_gradient(alpha, np.sin(mid)) * np.cos(mid)
    arc = np.ones_like(delta)                                              # arc / chord of each beat
    turning = np.abs(delta) > 1e-9
    arc[turning] = 0.5 * delta[turning] / np.sin(0.5 * delta[turning])
    speed = float(np.mean(np.hypot(chord[..., 0], chord[..., 1]) * arc))
    drift = np.angle(np.mean(np.exp(1j * (np.arctan2(chord[..., 1], chord[..., 0]) - mid))))
    th1 = theta_beats[:, 1]
    start_turn = np.mean(th1 - theta_start - 1.5 * (omega0 + omega1 * comoving_body_gradient(alpha, np.sin(th1))
                                                     * np.cos(th1)))
    return float(omega0), float(omega1), speed, float(drift), float(start_turn)


def calibrate(scene: Scene, c0_nodes=C0_NODES, sigma_nodes=SIGMA_NODES, steps: int = CALIBRATION_STEPS,
              beats: int = CALIBRATION_BEATS, transient: int = CALIBRATION_TRANSIENT,
              alpha: float = CALIBRATION_ALPHA, angles: int = CALIBRATION_ANGLES,
              progress: Callable[[int, float, float], None] | None = None) -> dict:
    """Measure the rates of ``scene``'s flagellum on the bead chain at every node: one batch of
    len(c0_nodes) x ``angles`` swimmers per sigma node. Returns name -> (n_sigma, n_c0) arrays and
    ``wall_s``; ``progress(j, sigma, seconds)`` is called after each sigma node."""
    c0_nodes, sigma_nodes = np.asarray(c0_nodes, float), np.asarray(sigma_nodes, float)
    out = {name: np.empty((len(sigma_nodes), len(c0_nodes))) for name in RATE_NAMES}
    starts = np.arange(angles) * (2.0 * math.pi / angles) + 0.25
    t_start = time.perf_counter()
    for j, sigma in enumerate(sigma_nodes):
        t0 = time.perf_counter()
        sc = calibration_scene(scene, float(sigma), steps, beats, transient, alpha)
        sw = Swimmers(sc, batch=len(c0_nodes) * angles)
        sw.reset(np.tile(starts, len(c0_nodes)), np.zeros((sw.batch, 2)))
        sw.c0[:] = np.repeat(c0_nodes, angles)
        spb = sc.run.samples_per_beat
        samples = sw.advance(beats, spb, warn_substeps=False)
        theta_beats = beat_average(samples.theta, spb)
        ends = samples.com[:, spb - 1::spb]
        for m in range(len(c0_nodes)):
            rows = slice(m * angles, (m + 1) * angles)
            fit = fit_rates(theta_beats[rows], ends[rows], starts, alpha, transient)
            for name, value in zip(RATE_NAMES, fit):
                out[name][j, m] = value
        if progress is not None:
            progress(j, float(sigma), time.perf_counter() - t0)
    out["wall_s"] = time.perf_counter() - t_start
    return out


def provenance(scene_name: str, steps: int, beats: int, transient: int, alpha: float, angles: int,
               wall_s: float) -> dict:
    """Where a table came from: the scene, the chain's resolution, the code, the time and the load."""
    from viscogym.utils.version import VERSION

    return {"scene": scene_name, "integrator": {"kind": "implicit", "steps_per_beat": steps},
            "measurement": {"field": "comoving", "alpha": alpha, "beats": beats, "transient": transient,
                            "start_angles": angles},
            "code_version": VERSION, "created": datetime.now(timezone.utc).isoformat(timespec="seconds"),
            "wall_s": round(wall_s, 1), "load_average": [round(x, 2) for x in os.getloadavg()]}
