"""Shared pieces of the reproduction: run configuration, point builders, fits, checks, plots, CSV."""
from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import numpy as np

from viscogym.utils import files
from viscogym.utils.angles import wrap

ALPHA = 0.4                     # the paper's gradient for Omega(theta), C0 and Sp^4 studies
FRICTION_RATIO = 1.81           # xi_perp / xi_par
AC_L = 6.28                     # curvature amplitude Ac L
C0_STRAIGHT, C0_TROCHOID = -0.0157, -0.0628
FIT_BEATS, TRANSIENT = 12, 2    # Omega: slope of the beat-averaged theta over beats 2..11
# At large Sp^4 the start from a straight rod leaves a slowly decaying rotation (about -2e-4 rad per
# beat after 2 beats at Sp^4 = 1e4, -5e-6 after 10, 1e-10 after 40): the Sp^4 studies fit over beats 20..29.
SP4_BEATS, SP4_TRANSIENT = 30, 20


@dataclass(frozen=True)
class Config:
    """What one reproduction run uses: N beads and the sizes of the grids (``quick`` shrinks both)."""
    quick: bool = False

    @property
    def n(self) -> int:
        return 30 if self.quick else 50

    def pick(self, full, quick):
        return quick if self.quick else full

    def angles(self, full: int = 24, quick: int = 8) -> list[float]:
        """Start angles theta0 on an even grid over [-pi, pi)."""
        k = self.pick(full, quick)
        return [float(-math.pi + 2.0 * math.pi * i / k) for i in range(k)]

    @property
    def label(self) -> str:
        return f"N = {self.n}" + (" (quick)" if self.quick else "")


# --------------------------------------------------------------------------------- point builders
def comoving(alpha: float, **over) -> dict:
    return {"field.kind": "comoving", "field.alpha": float(alpha), **over}


def uniform(**over) -> dict:
    return {"field.kind": "uniform", "field.alpha": 0.0, **over}


def angles_point(cfg: Config, thetas, over: dict, friction: bool = False, beats: int = FIT_BEATS,
                 transient: int = TRANSIENT) -> dict:
    p = {"task": "angles", "n": cfg.n, "thetas": [float(t) for t in thetas], "beats": int(beats),
         "transient": int(transient), "over": dict(sorted(over.items()))}
    if friction:
        p["friction"] = True
    return p


def long_point(cfg: Config, theta0: float, beats: int, over: dict, com: bool = False,
               stop_windings: float | None = None, stop_converged: float | None = None,
               window: int = 100) -> dict:
    p = {"task": "long", "n": cfg.n, "theta0": float(theta0), "beats": int(beats), "transient": TRANSIENT,
         "over": dict(sorted(over.items())), "com": bool(com), "chunk": 100}
    if stop_windings is not None:
        p["stop_windings"] = float(stop_windings)
    if stop_converged is not None:
        p["stop_converged"] = float(stop_converged)
        p["window"] = int(window)
    return p


def omega0_point(cfg: Config, c0: float, **over) -> dict:
    """Omega0 (alpha = 0, uniform field) and the free-swimming speed, amplitude, friction at C0 L = c0."""
    return angles_point(cfg, [0.0], uniform(**{"flagellum.c0": float(c0)}, **over), friction=True)


# --------------------------------------------------------------------------------- fits
def fit_cosine(theta, omega, alpha) -> float:
    """Least-squares Omega1 of Omega = Omega1 alpha cos(theta) (one parameter, all points)."""
    x = np.asarray(alpha, dtype=float) * np.cos(np.asarray(theta, dtype=float))
    y = np.asarray(omega, dtype=float)
    return float((x * y).sum() / (x * x).sum())


def fit_offset_cosine(theta, omega) -> tuple[float, float, float]:
    """Least squares of Omega = Omega0 + A cos(theta) + B sin(theta); returns (Omega0, A, B)."""
    th = np.asarray(theta, dtype=float)
    m = np.stack([np.ones_like(th), np.cos(th), np.sin(th)], axis=1)
    coef, *_ = np.linalg.lstsq(m, np.asarray(omega, dtype=float), rcond=None)
    return float(coef[0]), float(coef[1]), float(coef[2])


def periodic_roots(theta, omega) -> list[tuple[float, float]]:
    """Zeros of Omega(theta) from samples on a periodic grid, by linear interpolation between the
    neighbours that change sign; returns [(theta*, dOmega/dtheta there)], theta* in (-pi, pi]."""
    th = wrap(theta)
    order = np.argsort(th)
    th, om = th[order], np.asarray(omega, dtype=float)[order]
    th_next = np.append(th[1:], th[0] + 2.0 * np.pi)
    om_next = np.append(om[1:], om[0])
    roots = []
    for a, b, fa, fb in zip(th, th_next, om, om_next):
        if fa == 0.0 or fa * fb < 0.0:
            t = a + (b - a) * fa / (fa - fb) if fa != fb else a
            roots.append((float(wrap(t)), float((fb - fa) / (b - a))))
    return roots


def crossings(theta, level: float, start: int = 0) -> list[float]:
    """Fractional indices where a monotonic-ish series theta passes level + 2 pi k (k = 1, 2, ...)
    counted from theta[start], by linear interpolation."""
    th = np.asarray(theta, dtype=float)
    sign = 1.0 if th[-1] >= th[start] else -1.0
    out, k = [], 1
    for i in range(start, len(th) - 1):
        target = level + sign * 2.0 * math.pi * k
        if (th[i] - target) * sign < 0.0 <= (th[i + 1] - target) * sign:
            out.append(i + (target - th[i]) / (th[i + 1] - th[i]))
            k += 1
    return out


def interp(series, index: float) -> float:
    s = np.asarray(series, dtype=float)
    return float(np.interp(index, np.arange(len(s)), s))


# --------------------------------------------------------------------------------- checks
@dataclass
class Check:
    """One row of the summary: what the paper says, what we measured, whether they agree."""
    figure: str
    quantity: str
    paper: str
    ours: str
    tolerance: str
    agree: bool
    note: str = ""

    def row(self) -> dict:
        return {"figure": self.figure, "quantity": self.quantity, "paper": self.paper, "this project": self.ours,
                "tolerance": self.tolerance, "agree": "yes" if self.agree else "NO", "note": self.note}


def rel(a: float, b: float) -> float:
    return abs(a / b - 1.0)


# --------------------------------------------------------------------------------- figures
@dataclass
class Figure:
    """A reproduced result: the sweep points it needs and the function that turns their results into
    ``<name>.png``, ``<name>.csv`` and summary checks."""
    name: str
    title: str
    points: Callable[[Config], list[dict]]
    make: Callable[[Config, list[dict], list[Any], Path], list[Check]]
    cost: str = ""


def write_csv(path: Path, rows: list[dict]) -> None:
    keys: list[str] = []
    for r in rows:
        for k in r:
            if k not in keys:
                keys.append(k)
    with open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        for r in rows:
            w.writerow({k: _fmt(r.get(k)) for k in keys})


def _fmt(v):
    if v is None:
        return ""
    if isinstance(v, float):
        return repr(v)
    return v


def pyplot():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def save(fig, path: Path, cfg: Config) -> None:
    fig.text(0.995, 0.005, f"viscogym reproduce, {cfg.label}, implicit integrator", ha="right", va="bottom",
             fontsize=7, color="0.4")
    fig.tight_layout()
    files.save_figure(fig, path, dpi=120)
    import matplotlib.pyplot as plt
    plt.close(fig)


THEORY_STYLE = {"color": "k", "ls": "--", "lw": 1.4}
PAPER_STYLE = {"color": "tab:gray", "ls": ":", "lw": 1.6}


def colors(k: int):
    plt = pyplot()
    cmap = plt.get_cmap("viridis")
    return [cmap(0.1 + 0.8 * i / max(1, k - 1)) for i in range(k)]


def label_omega_theta(ax, fit_label: str, title: str) -> None:
    """Axes, limits, title and legend of an Omega(theta) figure (the fit drawn dashed in black)."""
    ax.plot([], [], "k--", lw=1.1, label=fit_label)
    ax.set_xlabel("theta (rad), mid-window beat average")
    ax.set_ylabel("Omega tau (rad per beat)")
    ax.set_xlim(-math.pi, math.pi)
    ax.set_title(title)
    ax.legend(fontsize=8, loc="center left", bbox_to_anchor=(1.01, 0.5))
