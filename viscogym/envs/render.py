"""rgb_array frames of a swimmer: the viscosity field, the centre-of-mass trail and the flagellum."""
from __future__ import annotations

import math
from typing import Sequence

import numpy as np


RENDER_FPS = 10
"""Frames per second of rendered videos: one frame per beat."""

class Renderer:
    """Frames of one flagellum: the viscosity field (colour, contours of ln eta every 0.1), the
    centre-of-mass trail (red) and the flagellum (black, head bead 0 dark red), in a square view
    ``view`` L wide centred on the swimmer; a 1 L scale bar at the bottom left. Plain numpy."""

    CONTOUR = 0.1      # ln eta spacing of the contour lines
    LOG_ETA_SPAN = 1.5  # colour scale covers ln eta in [-span, span]
    LANDSCAPE_VIEW = 5.0  # a grid field's view is this many correlation lengths wide

    def __init__(self, size: int = 400, view: float = 4.0, span: float = LOG_ETA_SPAN):
        import matplotlib

        if size < 64 or size % 2:
            raise ValueError(f"render_size = {size}: must be an even number >= 64 (video encoders need even sizes)")
        self.size, self.view, self.span = size, view, span
        self.scale = size / view  # pixels per L
        lut = matplotlib.colormaps["RdYlBu_r"](np.linspace(0.0, 1.0, 256))[:, :3]
        self.lut = (255 * (0.55 * lut + 0.45)).astype(np.uint8)   # pale, so the flagellum stands out
        c = (np.arange(size) + 0.5 - size / 2) / self.scale
        self.dx = c[None, :]
        self.dy = -c[:, None]

    @classmethod
    def for_scene(cls, scene, size: int = 400) -> "Renderer":
        """The renderer of a scene: 4 L wide; a grid field LANDSCAPE_VIEW correlation lengths wide
        (at least 4 L), its colours spanning +-contrast, so that its patches and maxima show."""
        f = scene.field
        if f.kind != "grid":
            return cls(size)
        return cls(size, view=max(4.0, cls.LANDSCAPE_VIEW * f.correlation_length), span=max(f.contrast, 0.1))

    def frame(self, swimmers, i: int, trail: Sequence[np.ndarray]) -> np.ndarray:
        """The frame of swimmer i of the :class:`~viscogym.simulation.Swimmers` batch ``swimmers``
        with its centre-of-mass ``trail`` (points, L)."""
        pos = swimmers.pos[i]
        centre = pos.mean(axis=0)
        log_eta = self._log_eta(swimmers, i, centre)
        idx = np.clip((log_eta / self.span + 1.0) * 127.5, 0, 255).astype(np.intp)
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

    def _log_eta(self, swimmers, i, centre):
        if swimmers.uniform_field:
            return np.float64(0.0)  # one colour
        return swimmers.log_viscosity_grid(i, centre[0] + self.dx[0], centre[1] + self.dy[:, 0], centre)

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

