"""Grid viscosity fields: ln(eta / eta0) at the nodes of a square grid, from a file or a generator.

A grid of n x n nodes with spacing h is centred on the origin: node [j, m] lies at
(x0 + m h, y0 + j h) with x0 = y0 = -(n - 1) h / 2. Generators (numpy, seeded, so the same seed
gives the same landscape bit for bit):

- ``patches``: ln eta = sum_k A_k exp(-|r - c_k|^2 / (2 w_k^2)), ``patches`` Gaussian patches of
  height A_k = contrast x U(0.4, 1), width w_k = correlation_length x U(0.6, 1.4), centred
  uniformly within 40 % of the grid's width of the origin: local maxima of different heights.
- ``random``: a smooth Gaussian random field of standard deviation ``contrast`` and correlation
  function exp(-r^2 / (2 correlation_length^2)) (white noise filtered in Fourier space; periodic).
- ``peak``: one Gaussian of height ``contrast`` and width ``correlation_length`` centred at a
  random point 20-40 % of the grid's width from the origin.

Each generator is shifted so that ln eta = 0 at the origin's nearest node (a swimmer starting at
the origin starts at eta0, as in the gradient fields).
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from viscogym.simulation.scene import LOG_ETA_LIMIT, GRID_NODES_LIMIT, SceneError, ViscosityField
from viscogym.utils import files

GRID_FILE_LIMIT = 8 * GRID_NODES_LIMIT ** 2 + 4096
"""Largest .npy grid file read, bytes."""


def grid_origin(shape: tuple[int, int], spacing: float) -> tuple[float, float]:
    """(x0, y0): the position of node [0, 0] of a grid of ``shape`` (ny, nx) centred on the origin."""
    ny, nx = shape
    return -(nx - 1) * spacing / 2.0, -(ny - 1) * spacing / 2.0


def _node_positions(n: int, spacing: float) -> np.ndarray:
    return (np.arange(n) - (n - 1) / 2.0) * spacing


def _gaussians(n, spacing, centres, heights, widths, periodic) -> np.ndarray:
    x = _node_positions(n, spacing)
    period = n * spacing
    out = np.zeros((n, n))
    for (cx, cy), a, w in zip(centres, heights, widths):
        dx = x - cx
        dy = x - cy
        if periodic:     # the nearest image of each centre
            dx -= period * np.round(dx / period)
            dy -= period * np.round(dy / period)
        out += a * np.exp(-(dy[:, None] ** 2 + dx[None, :] ** 2) / (2.0 * w * w))
    return out


def generate(field: ViscosityField, seed: int | None = None) -> np.ndarray:
    """ln(eta / eta0) (nodes, nodes) of the field's generator, seeded with ``seed`` (default field.seed)."""
    rng = np.random.default_rng(field.seed if seed is None else seed)
    n, h, ell, c = field.nodes, field.spacing, field.correlation_length, field.contrast
    width = n * h
    periodic = field.boundary == "periodic"
    if field.generator == "patches":
        k = field.patches
        radius = 0.4 * width * np.sqrt(rng.uniform(0.0, 1.0, k))
        angle = rng.uniform(-math.pi, math.pi, k)
        centres = np.stack([radius * np.cos(angle), radius * np.sin(angle)], axis=1)
        out = _gaussians(n, h, centres, c * rng.uniform(0.4, 1.0, k), ell * rng.uniform(0.6, 1.4, k), periodic)
    elif field.generator == "peak":
        radius = width * rng.uniform(0.2, 0.4)
        angle = rng.uniform(-math.pi, math.pi)
        out = _gaussians(n, h, [(radius * math.cos(angle), radius * math.sin(angle))], [c], [ell], periodic)
    else:
        k = 2.0 * math.pi * np.fft.fftfreq(n, d=h)
        k2 = k[:, None] ** 2 + k[None, :] ** 2
        noise = rng.standard_normal((n, n))
        z = np.fft.ifft2(np.fft.fft2(noise) * np.exp(-k2 * ell * ell / 4.0)).real
        std = z.std()
        out = c * (z - z.mean()) / std if std > 0.0 else np.zeros((n, n))
    centre = (n - 1) // 2
    return out - out[centre, centre]


def read_grid_file(path: str | Path) -> np.ndarray:
    """ln(eta / eta0) from a .npy file of eta / eta0 (2-D, finite, positive; no pickles)."""
    where = f"field.grid_file = {str(path)!r}"
    try:
        eta = files.read_npy(path, "field.grid_file =", GRID_FILE_LIMIT)
    except files.UserFileError as err:
        raise SceneError(str(err)) from None
    if not isinstance(eta, np.ndarray) or eta.ndim != 2 or eta.dtype.kind not in "iuf":
        raise SceneError(f"{where}: expected a 2-D array of real numbers, got "
                         f"{getattr(eta, 'shape', '?')} of {getattr(eta, 'dtype', type(eta))}")
    if min(eta.shape) < 4 or max(eta.shape) > GRID_NODES_LIMIT:
        raise SceneError(f"{where}: shape {eta.shape}; allowed: 4 .. {GRID_NODES_LIMIT} nodes per side")
    eta = eta.astype(np.float64)
    if not np.all(np.isfinite(eta)) or not np.all(eta > 0.0):
        raise SceneError(f"{where}: eta / eta0 must be finite and > 0 at every node")
    return np.log(eta)


def check_range(log_eta: np.ndarray, where: str) -> np.ndarray:
    """``log_eta`` if |ln eta| <= LOG_ETA_LIMIT at every node, else SceneError."""
    worst = float(np.max(np.abs(log_eta)))
    if worst > LOG_ETA_LIMIT:
        raise SceneError(f"{where}: |ln(eta / eta0)| reaches {worst:.4g} at a node; allowed: <= {LOG_ETA_LIMIT:g} "
                         f"(eta from {math.exp(-LOG_ETA_LIMIT):.1g} to {math.exp(LOG_ETA_LIMIT):.1g} eta0)")
    return log_eta


def scene_grid(field: ViscosityField, seed: int | None = None) -> np.ndarray:
    """The node values ln(eta / eta0) of a grid field: its file, or its generator (seed: field.seed)."""
    if field.grid_file:
        return check_range(read_grid_file(field.grid_file), f"field.grid_file = {field.grid_file!r}")
    return check_range(generate(field, seed), f"field.generator = {field.generator!r} (contrast {field.contrast:g})")
