"""The orientation model's calibration tables: measured on the bead chain, stored as JSON.

A table holds Omega0 (rad / tau), Omega1 (rad / tau per unit of L grad ln eta), the speed v (L / tau),
the drift angle phi (rad, velocity against polarity) and the start turn (rad, while the beat of a
straight rod develops) of one flagellum at nodes of C0 L and of
sigma = log10 Sp^4_eff (the local sperm number, Sp^4 eta / eta0: a swimmer in eta = 10 eta0 beats
like one at ten times the scene's Sp^4). :func:`calibrate` measures them; :func:`save_rates` and
:func:`load_rates` keep them as plain JSON (data only: a table a user receives cannot run code),
with their provenance. The package ships the tables of its scenes in ``viscogym/simulation/rates/``;
``viscogym calibrate SCENE --out FILE`` regenerates one.
"""
from __future__ import annotations

import json
import math
import os
import time
from datetime import datetime, timezone
from importlib import resources
from pathlib import Path
from typing import Callable

import numpy as np

from viscogym.physics.orientation import comoving_body_gradient
from viscogym.physics.params import RATE_NAMES, Rates, pad_table
from viscogym.simulation.scene import Scene, SceneError, one_line, validate_scene

FORMAT = "viscogym-rates"
VERSION = 1
FLAGELLUM_KEYS = ("beads", "amplitude", "wavelength", "friction_ratio", "stiffness")
"""The flagellum keys a table is measured for (C0 and Sp^4 are its axes; the bead mass only
matters to the inertial integrator)."""

C0_NODES = np.linspace(-1.0, 1.0, 21)
SIGMA_NODES = np.linspace(0.0, 4.0, 17)          # Sp^4_eff from 1 to 1e4
CALIBRATION_ALPHA = 0.2                          # the comoving gradient Omega1 is measured in
CALIBRATION_STEPS = 384                          # implicit steps per beat (Omega1 within ~0.2 % of converged)
CALIBRATION_BEATS, CALIBRATION_TRANSIENT = 12, 2
CALIBRATION_ANGLES = 4                           # start angles per node: Omega1 from cos(theta) at all of them
MAX_TABLE_BYTES = 1 << 22


def shipped_dir() -> Path:
    return Path(str(resources.files("viscogym.simulation") / "rates"))


def flagellum_key(scene: Scene) -> dict:
    f = scene.flagellum
    return {k: getattr(f, k) for k in FLAGELLUM_KEYS}


def _matches(a: dict, b: dict) -> bool:
    return all(math.isclose(float(a[k]), float(b[k]), rel_tol=1e-12, abs_tol=0.0) for k in FLAGELLUM_KEYS)


# -- reading and writing ------------------------------------------------------------------------
def read_table(path: str | Path) -> dict:
    """The JSON table at ``path``, checked: its format, its axes, four finite arrays of their shape."""
    path = Path(path)
    where = f"model.rates = {one_line(str(path), 200)}"
    try:
        if path.stat().st_size > MAX_TABLE_BYTES:
            raise SceneError(f"{where}: larger than {MAX_TABLE_BYTES} bytes, not a calibration table")
        data = json.loads(path.read_text(encoding="utf-8"))
    except OSError as err:
        raise SceneError(f"{where}: cannot be read ({err.strerror or err})") from None
    except (UnicodeDecodeError, json.JSONDecodeError) as err:
        raise SceneError(f"{where}: not a JSON calibration table ({err})") from None
    if not isinstance(data, dict) or data.get("format") != FORMAT or data.get("version") != VERSION:
        raise SceneError(f"{where}: not a {FORMAT} table of version {VERSION} (regenerate it with viscogym calibrate)")
    try:
        shape = (int(data["log10_sp4"]["count"]), int(data["c0"]["count"]))
        for axis in ("c0", "log10_sp4"):
            if not (math.isfinite(data[axis]["min"]) and data[axis]["step"] > 0 and data[axis]["count"] >= 2):
                raise ValueError(f"axis {axis}: needs a finite min, step > 0 and count >= 2")
        for name in RATE_NAMES:
            arr = np.asarray(data[name], dtype=float)
            if arr.shape != shape or not np.all(np.isfinite(arr)):
                raise ValueError(f"{name}: expected finite values of shape {shape}")
        missing = [k for k in FLAGELLUM_KEYS if k not in data["flagellum"]]
        if missing:
            raise ValueError(f"flagellum: missing {missing}")
    except (KeyError, TypeError, ValueError) as err:
        raise SceneError(f"{where}: malformed table ({err})") from None
    return data


def table_rates(data: dict, scene: Scene) -> Rates:
    """The kernel bundle of table ``data`` for the swimmers of ``scene`` (its Sp^4 at eta0)."""
    values = pad_table(np.stack([np.asarray(data[name], dtype=float) for name in RATE_NAMES]))
    return Rates(values, float(data["c0"]["min"]), float(data["c0"]["step"]), float(data["log10_sp4"]["min"]),
                 float(data["log10_sp4"]["step"]), math.log10(scene.flagellum.sp4))


def find_table(scene: Scene) -> dict:
    """The table of ``scene``'s flagellum: ``model.rates``, else the shipped one that matches."""
    key = flagellum_key(scene)
    if scene.model.rates:
        data = read_table(scene.model.rates)
        if not _matches(data["flagellum"], key):
            raise SceneError(f"model.rates = {one_line(scene.model.rates, 200)}: measured for the flagellum "
                             f"{data['flagellum']}, not this scene's {key}")
        return data
    for path in sorted(shipped_dir().glob("*.json")):
        data = read_table(path)
        if _matches(data["flagellum"], key):
            return data
    raise SceneError(f"model.kind = 'spp': no shipped calibration table for the flagellum {key}; make one with "
                     "`viscogym calibrate SCENE --out rates.json` and set model.rates = 'rates.json'")


def save_rates(path: str | Path, c0_nodes, sigma_nodes, values: dict, scene: Scene, provenance: dict) -> None:
    """Write a table (``values``: name -> (n_sigma, n_c0)) as JSON, atomically."""
    c0_nodes, sigma_nodes = np.asarray(c0_nodes), np.asarray(sigma_nodes)
    data = {"format": FORMAT, "version": VERSION, "flagellum": flagellum_key(scene),
            "c0": {"min": float(c0_nodes[0]), "step": float(c0_nodes[1] - c0_nodes[0]), "count": len(c0_nodes)},
            "log10_sp4": {"min": float(sigma_nodes[0]), "step": float(sigma_nodes[1] - sigma_nodes[0]),
                          "count": len(sigma_nodes)},
            **{name: np.asarray(values[name]).tolist() for name in RATE_NAMES},
            "provenance": provenance}
    path = Path(path)
    tmp = path.with_name(path.name + ".partial")
    tmp.write_text(json.dumps(data, indent=1) + "\n", encoding="utf-8")
    os.replace(tmp, path)


# -- measuring --------------------------------------------------------------------------------
def calibration_scene(scene: Scene, sigma: float, steps: int, beats: int, transient: int, alpha: float) -> Scene:
    """The bead chain of ``scene`` at Sp^4 = 10^sigma in the comoving gradient alpha along +y."""
    flagellum = {**scene.flagellum.model_dump(), "sp4": 10.0 ** sigma, "c0": 0.0}
    return validate_scene({"flagellum": flagellum,
                           "field": {"kind": "comoving", "alpha": alpha, "direction": math.pi / 2},
                           "integrator": {"kind": "implicit", "steps_per_beat": steps},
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
    from viscogym.simulation.swimmers import Swimmers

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
        theta_beats = samples.theta.reshape(sw.batch, beats, spb).mean(axis=2)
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
    from viscogym import __version__

    return {"scene": scene_name, "integrator": {"kind": "implicit", "steps_per_beat": steps},
            "measurement": {"field": "comoving", "alpha": alpha, "beats": beats, "transient": transient,
                            "start_angles": angles},
            "code_version": __version__, "created": datetime.now(timezone.utc).isoformat(timespec="seconds"),
            "wall_s": round(wall_s, 1), "load_average": [round(x, 2) for x in os.getloadavg()]}
