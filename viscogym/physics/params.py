"""The named bundles every kernel takes, and the one definition of each packed layout.

Kernels receive a few NamedTuples instead of long positional lists, so a swapped argument is a
type or name error, not a silent wrong result. numba compiles them as typed tuples (the fields are
read by name at no cost). Units: lengths in L, times in tau, friction in xi_perp L at eta0.

- :class:`Chain`: the flagellum (geometry, beat, elasticity, friction): one per batch.
- :class:`Field`: the viscosity field: its kind, one :data:`FIELD_DTYPE` record per swimmer and the
  node values of the grid fields.
- :class:`Noise`: the noise acting on every swimmer (rotational diffusion).
- :class:`Steps`: how one kernel call steps (dt, samples, steps per sample).
- :class:`State`: the batch state, arrays over the B swimmers.
- :class:`Record`: what a kernel call writes: samples and health counters.
"""
from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np


class Chain(NamedTuple):
    """A bead-spring flagellum of n beads (units L, tau, xi_perp L)."""
    n: int            # beads
    b: float          # bond rest length, L / (n - 1)
    omega: float      # beat angular frequency, 2 pi / tau
    q: float          # wave number 2 pi / lambda, 1 / L
    ac: float         # curvature amplitude Ac, 1 / L
    k: float          # bond spring constant, xi_perp L / tau per length
    kappa: float      # bending rigidity, xi_perp L^4 / tau
    kb3: float        # kappa / b^3, the prefactor of the discrete bending energy
    xi_perp: float    # perpendicular friction per bead at eta0
    xi_par: float     # parallel friction per bead at eta0
    mass: float       # bead mass, xi_perp L tau (verlet only)


FIELD_KINDS = {"uniform": 0, "comoving": 1, "linear": 2, "exponential": 3, "grid": 4}
"""Scene name of a viscosity field -> the kind code the kernels branch on."""

UNIFORM, COMOVING, LINEAR, EXPONENTIAL, GRID = (FIELD_KINDS[k] for k in ("uniform", "comoving", "linear",
                                                                        "exponential", "grid"))

LOG_ETA_RUN_LIMIT = 20.0
"""|ln eta / eta0| at any bead beyond which a run stops (measured: at N = 20 the implicit step's
speed is within 0.3 % of an 8x finer step at ln eta = -15, and wrong by order one at -20)."""

POSITION_RUN_LIMIT = 1e7
"""|x| or |y| of any bead (L) beyond which a run stops: ten times the largest start (1e6 L); there
float64 still resolves the bead spacing b = L / (N - 1) to about 1e-7 b at N = 30."""

FIELD_DTYPE = np.dtype([("alpha", np.float64),    # relative gradient L |grad eta| / eta0
                        ("dx", np.float64),       # unit gradient direction at t = 0, x
                        ("dy", np.float64),       # unit gradient direction at t = 0, y
                        ("floor", np.float64),    # lowest eta / eta0 of the linear field
                        ("rate", np.float64),     # rotation rate of the gradient direction, rad / tau
                        ("grid", np.int64),       # grid field: index of this swimmer's grid in Field.grids
                        ("x0", np.float64),       # grid field: position of node [0, 0], L
                        ("y0", np.float64),
                        ("h", np.float64),        # grid field: node spacing, L
                        ("periodic", np.int64)],  # grid field: 1 periodic, 0 clamped at the edge
                       align=True)
"""One swimmer's field parameters (a numpy record; the kernels read them by name)."""

NO_GRIDS = np.zeros((1, 4, 4))
"""The ``Field.grids`` of the fields that have no grid (never read)."""


class Field(NamedTuple):
    """The viscosity field of a batch: ``kind`` (FIELD_KINDS), ``params`` (B,) of FIELD_DTYPE and,
    for the grid field, ``grids`` (G, ny, nx): ln(eta / eta0) at the nodes, node [j, m] at
    (x0 + m h, y0 + j h); swimmer i reads grids[params[i].grid]."""
    kind: int
    params: np.ndarray
    grids: np.ndarray = NO_GRIDS


def field_params(batch: int, alpha: float, direction: float, floor: float, rate: float = 0.0) -> np.ndarray:
    """(batch,) FIELD_DTYPE records, all with the gradient ``alpha`` along ``direction`` (rad from +x)
    at t = 0, turning at ``rate`` rad / tau; no grid."""
    out = np.zeros(batch, dtype=FIELD_DTYPE)
    out["alpha"] = alpha
    out["dx"] = math.cos(direction)
    out["dy"] = math.sin(direction)
    out["floor"] = floor
    out["rate"] = rate
    out["h"] = 1.0
    return out


class Noise(NamedTuple):
    """Noise on every swimmer of a batch."""
    rotational_diffusion: float   # D_r, 1 / tau: a rigid rotation kick of variance 2 D_r dt per step


class Steps(NamedTuple):
    """One kernel call: n_samples samples, each after steps_per_sample steps of dt (tau); the
    implicit integrator's BDF ``order`` (2 or 3; the other integrators ignore it)."""
    dt: float
    n_samples: int
    steps_per_sample: int
    order: int = 2


class State(NamedTuple):
    """The state of B swimmers of N beads (arrays, changed in place by the kernels)."""
    pos: np.ndarray        # (B, N, 2) bead positions r_n, L
    vel: np.ndarray        # (B, N, 2) verlet: velocities; implicit: (r_n - r_{n-1}) / dt
    vel_prev: np.ndarray   # (B, N, 2) implicit: (r_{n-1} - r_{n-2}) / dt (BDF2's first guess, BDF3's history)
    vel_prev2: np.ndarray  # (B, N, 2) implicit: (r_{n-2} - r_{n-3}) / dt (BDF3's first guess)
    vel_prev3: np.ndarray  # (B, N, 2) implicit: (r_{n-3} - r_{n-4}) / dt (BDF3's first guess)
    t: np.ndarray          # (B,) time, tau
    c0: np.ndarray         # (B,) mean spontaneous curvature C0, 1 / L
    theta: np.ndarray      # (B,) last polarity angle, unwrapped, rad
    rng: np.ndarray        # (B,) uint64 state of each swimmer's random stream (noise)
    start: np.ndarray      # (B,) int64 implicit: start steps still to take (implicit.START_STEPS after a reset)


class Record(NamedTuple):
    """What one kernel call writes (samples) and accumulates (health counters)."""
    theta: np.ndarray          # (B, n_samples) polarity angle at each sample, rad
    com: np.ndarray            # (B, n_samples, 2) centre of mass at each sample, L
    max_strain: np.ndarray     # (B,) largest |l - b| / b seen at any sample
    status: np.ndarray         # (B,) int64 sampling status code (OK while running)
    newton_iters: np.ndarray   # (B,) int64 Newton iterations (implicit)
    substeps: np.ndarray       # (B,) int64 backward-Euler substeps of failed steps (implicit)


RATE_NAMES = ("omega0", "omega1", "speed", "drift", "start_turn")
"""The rates of the orientation model, in the order of ``Rates.values``: Omega0 (rad / tau), Omega1
(rad / tau per unit of L grad ln eta), the speed v (L / tau), the drift angle phi (rad) between
the velocity and the polarity, and the turn (rad) of a straight rod's polarity while its beat
starts (the first beat after a reset)."""


class Rates(NamedTuple):
    """The orientation model's calibration table: ``values`` (5, n_sigma + 2, n_c0 + 2) of RATE_NAMES
    at the nodes C0 L = c0_min + (m - 1) c0_step (columns) and sigma = log10 Sp^4_eff = sigma_min +
    (j - 1) sigma_step (rows), Sp^4_eff = Sp^4 eta / eta0 the local sperm number, padded with one
    node of linear extrapolation on each side (:func:`pad_table`)."""
    values: np.ndarray
    c0_min: float
    c0_step: float
    sigma_min: float
    sigma_step: float
    log10_sp4: float   # log10 Sp^4 of the scene at eta0


class Orientation(NamedTuple):
    """The state of B swimmers of the orientation model (arrays, changed in place by its kernel)."""
    xy: np.ndarray       # (B, 2) centre, L
    theta: np.ndarray    # (B,) polarity angle, unwrapped, rad
    t: np.ndarray        # (B,) time, tau
    c0: np.ndarray       # (B,) mean spontaneous curvature C0, 1 / L
    rng: np.ndarray      # (B,) uint64 state of each swimmer's random stream (noise)
    fresh: np.ndarray    # (B,) int64 1 until the first step after a reset (which adds the start turn)


def pad_table(values: np.ndarray) -> np.ndarray:
    """(K, n, m) node values -> (K, n + 2, m + 2), one ghost node on each side extrapolated linearly,
    so that the Catmull-Rom interpolant stays exact for bilinear data up to the edges."""
    v = np.asarray(values, dtype=float)
    v = np.concatenate([2 * v[:, :1] - v[:, 1:2], v, 2 * v[:, -1:] - v[:, -2:-1]], axis=1)
    v = np.concatenate([2 * v[:, :, :1] - v[:, :, 1:2], v, 2 * v[:, :, -1:] - v[:, :, -2:-1]], axis=2)
    return np.ascontiguousarray(v)
