"""From a scene to the viscosity field's parameter bundle (units: L = 1, tau = 1).

The field section becomes a :class:`~viscogym.physics.params.Field` with one record per swimmer;
the flagellum's :class:`~viscogym.physics.params.Chain` and the steps per beat are in
:mod:`viscogym.simulation.chain`.
"""
from __future__ import annotations

import numpy as np

from viscogym.physics.params import FIELD_KINDS, Field, field_params
from viscogym.simulation.landscapes import grid_origin, scene_grid
from viscogym.simulation.scene import Scene


def field_from_scene(scene: Scene, batch: int) -> Field:
    """The viscosity field of ``scene`` for ``batch`` swimmers (each with its own record; a grid
    field's swimmers share one grid, read from its file or made by its generator)."""
    fld = scene.field
    params = field_params(batch, fld.alpha, fld.direction, fld.floor, fld.rotation_rate)
    if fld.kind != "grid":
        return Field(FIELD_KINDS[fld.kind], params)
    grids = scene_grid(fld)[None]
    params["h"] = fld.spacing
    params["x0"], params["y0"] = grid_origin(grids.shape[1:], fld.spacing)
    params["periodic"] = fld.boundary == "periodic"
    return Field(FIELD_KINDS["grid"], params, np.ascontiguousarray(grids))
