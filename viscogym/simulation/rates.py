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
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from viscogym.physics.params import RATE_NAMES, Rates, pad_table
from viscogym.simulation.scene import Scene, SceneError, one_line
from viscogym.utils import files
from viscogym.utils.validation import first_error

FORMAT = "viscogym-rates"
VERSION = 1
FLAGELLUM_KEYS = ("beads", "amplitude", "wavelength", "friction_ratio", "stiffness")
"""The flagellum keys a table is measured for (C0 and Sp^4 are its axes; the bead mass only
matters to the inertial integrator)."""

MAX_TABLE_BYTES = 1 << 22
AXIS_LIMIT = 1e6
"""Largest |min| and step of a table axis (C0 L, log10 Sp^4)."""
MAX_AXIS_NODES = 4096
RATE_LIMIT = 100.0
"""Largest |rate| a table may hold (rad / tau or L / tau)."""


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
        RateTable.model_validate(data)
    except ValidationError as err:
        raise SceneError(f"{where}: malformed table: {first_error(err)}") from None
    shape = (data["log10_sp4"]["count"], data["c0"]["count"])
    for name in RATE_NAMES:
        if not _numbers_of_shape(data.get(name), shape):
            raise SceneError(f"{where}: malformed table: {name}: expected {shape[0]} rows of {shape[1]} JSON numbers "
                             "(log10_sp4 count x c0 count; no strings, booleans or nulls)")
        arr = np.asarray(data[name], dtype=float)
        if not np.all(np.isfinite(arr)):
            raise SceneError(f"{where}: malformed table: {name}: expected finite values of shape {shape} (log10_sp4 "
                             "count x c0 count)")
        if np.abs(arr).max() > RATE_LIMIT:
            raise SceneError(f"{where}: {name} reaches {np.abs(arr).max():.3g}; allowed: |value| <= {RATE_LIMIT:g} "
                             "(rad or L per beat: a flagellum swims about 0.15 L per beat)")
    lowest = min(min(row) for row in data["speed"])
    if lowest < 0.0:
        raise SceneError(f"{where}: speed reaches {lowest:.4g} L per beat; allowed: >= 0 (the speed along the "
                         "polarity P; a swimmer that backs up is not a calibration of this flagellum)")
    for axis in ("c0", "log10_sp4"):
        end = data[axis]["min"] + data[axis]["step"] * (data[axis]["count"] - 1)
        if not math.isfinite(end):
            raise SceneError(f"{where}: {axis}: its last node min + step (count - 1) = {end} is not finite")
    return data


def _numbers_of_shape(rows, shape: tuple[int, int]) -> bool:
    """``rows`` is a list of ``shape[0]`` lists of ``shape[1]`` JSON numbers (int or float, not bool)."""
    if not isinstance(rows, list) or len(rows) != shape[0]:
        return False
    return all(isinstance(row, list) and len(row) == shape[1] and all(type(v) in (int, float) for v in row)
               for row in rows)


class _Axis(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True)
    min: float = Field(ge=-AXIS_LIMIT, le=AXIS_LIMIT, allow_inf_nan=False)
    step: float = Field(gt=0.0, le=AXIS_LIMIT, allow_inf_nan=False)
    count: int = Field(ge=2, le=MAX_AXIS_NODES)


class _Flagellum(BaseModel):
    model_config = ConfigDict(extra="allow", strict=True)
    beads: int = Field(ge=3, le=100_000)
    amplitude: float = Field(allow_inf_nan=False)
    wavelength: float = Field(gt=0.0, allow_inf_nan=False)
    friction_ratio: float = Field(gt=0.0, allow_inf_nan=False)
    stiffness: float = Field(gt=0.0, allow_inf_nan=False)


class RateTable(BaseModel):
    """The schema of a calibration table (types strict: a count of 21.7, a step of true, beads "30"
    are refused; the rate arrays are checked against the axes' counts after it)."""
    model_config = ConfigDict(extra="allow", strict=True)
    format: str
    version: int
    flagellum: _Flagellum
    c0: _Axis
    log10_sp4: _Axis
    provenance: dict = Field(default_factory=dict)


def check_covers(data: dict, scene: Scene, where: str) -> None:
    """The table's axes must cover the scene: C0 L over the env's +-c0_max (and the flagellum's own
    C0), log10 Sp^4 at eta0 (the interpolation is clamped at the edges, so a table that does not
    reach them would run the swimmers on its edge values without a word)."""
    c0 = table_axis(data, "c0")
    need = max(scene.env.c0_max, abs(scene.flagellum.c0))
    if c0[0] > -need + 1e-9 or c0[-1] < need - 1e-9:
        raise SceneError(f"{where}: its C0 L axis spans [{c0[0]:.4g}, {c0[-1]:.4g}]; the scene needs [-{need:g}, {need:g}] "
                         f"(env.c0_max, flagellum.c0): calibrate a table that covers it")
    sig = table_axis(data, "log10_sp4")
    own = math.log10(scene.flagellum.sp4)
    if not sig[0] - 1e-9 <= own <= sig[-1] + 1e-9:
        raise SceneError(f"{where}: its log10 Sp^4 axis spans [{sig[0]:.4g}, {sig[-1]:.4g}]; the scene's flagellum "
                         f"has {own:.4g} at eta0: calibrate a table that covers it")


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
        where = f"model.rates = {one_line(scene.model.rates, 200)}"
        if not _matches(data["flagellum"], key):
            raise SceneError(f"{where}: measured for the flagellum {data['flagellum']}, not this scene's {key}")
        check_covers(data, scene, where)
        return data
    for path in sorted(shipped_dir().glob("*.json")):
        data = read_table(path)
        if _matches(data["flagellum"], key):
            check_covers(data, scene, f"the shipped table {path.name}")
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
