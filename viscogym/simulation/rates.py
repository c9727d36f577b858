"""The orientation model's calibration tables: measured on the bead chain, stored as JSON.

A table holds Omega0 (rad / tau), Omega1 (rad / tau per unit of L grad ln eta), the speed v (L / tau),
the drift angle phi (rad, velocity against polarity) and the start turn (rad, while the beat of a
straight rod develops) of one flagellum at nodes of C0 L and of
sigma = log10 Sp^4_eff (the local sperm number, Sp^4 eta / eta0: a swimmer in eta = 10 eta0 beats
like one at ten times the scene's Sp^4). :func:`viscogym.analysis.calibration.calibrate` measures them; :func:`save_rates` and
:func:`load_rates` keep them as plain JSON (data only: a table a user receives cannot run code),
with their provenance. The package ships the tables of its scenes in ``viscogym/simulation/rates/``;
``viscogym calibrate SCENE --out FILE`` regenerates one.
"""
from __future__ import annotations

import json
import math
import os
from importlib import resources
from pathlib import Path

import numpy as np

from viscogym.physics.params import RATE_NAMES, Rates, pad_table
from viscogym.simulation.scene import Scene, SceneError, one_line
from viscogym.utils import files

FORMAT = "viscogym-rates"
VERSION = 1
FLAGELLUM_KEYS = ("beads", "amplitude", "wavelength", "friction_ratio", "stiffness")
"""The flagellum keys a table is measured for (C0 and Sp^4 are its axes; the bead mass only
matters to the inertial integrator)."""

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
        data = files.read_json(path, "model.rates =", MAX_TABLE_BYTES)
    except files.UserFileError as err:
        raise SceneError(f"{err}; expected a JSON calibration table (viscogym calibrate)") from None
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


def table_axis(data: dict, name: str) -> np.ndarray:
    """The nodes of a table's axis ``name`` ("c0": C0 L; "log10_sp4": log10 Sp^4_eff), from its
    min, step and count."""
    axis = data[name]
    return axis["min"] + axis["step"] * np.arange(axis["count"])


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
    files.write_atomic(path, json.dumps(data, indent=1) + "\n", "calibration table")
