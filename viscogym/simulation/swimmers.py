"""A batch of flagella of one scene, stepped beat by beat by one of the integrators.

:class:`Swimmers` owns the state, the field (its direction per swimmer, ln eta anywhere) and the
failure reasons; everything above this layer talks to it, never to the kernels. Positions in L,
time in tau. A swimmer that tears (bond strain) or produces non-finite numbers raises
:class:`SimulationDiverged` naming the beat and the reason; nothing returns NaN.
"""
from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass

import numba
import numpy as np

from viscogym.physics.fields import log_viscosity_grid, log_viscosity_points
from viscogym.physics.implicit import implicit_advance, implicit_advance_serial
from viscogym.physics.params import Noise, Record, State, Steps
from viscogym.physics.sampling import OK, SKIPPED, SUMMARY_COLUMNS, beat_summary
from viscogym.physics.verlet import verlet_advance, verlet_advance_serial
from viscogym.simulation.errors import SimulationDiverged, SubdividedStepWarning, status_reason
from viscogym.simulation.model import (IMPLICIT_DEFAULT_STEPS, chain_from_scene, field_from_scene, steps_per_beat,
                                      verlet_dt_bound)
from viscogym.simulation.landscapes import scene_grid
from viscogym.simulation.scene import Scene, SceneError
from viscogym.simulation.threads import parallel_allowed


__all__ = ["Samples", "Swimmers", "SimulationDiverged", "SubdividedStepWarning", "straight_rod",
           "IMPLICIT_DEFAULT_STEPS"]


def straight_rod(n: int, b: float, theta: float, x: float, y: float) -> np.ndarray:
    """A straight chain with polarity angle theta (bead 0 ahead) and centre of mass (x, y)."""
    offs = ((n - 1) / 2.0 - np.arange(n)) * b
    return np.stack([x + offs * math.cos(theta), y + offs * math.sin(theta)], axis=-1)


@dataclass
class Samples:
    """Samples_per_beat records per beat: times (S,) of swimmer 0 (all swimmers share them unless
    they were reset at different times), unwrapped polarity angle (B, S), com (B, S, 2)."""
    t: np.ndarray
    theta: np.ndarray
    com: np.ndarray
    samples_per_beat: int


def noise_streams(scene: Scene, indices: np.ndarray, seeds=None) -> np.ndarray:
    """Start states (uint64) of the noise streams of swimmers ``indices``: from ``seeds`` (one int
    each) or, by default, from (noise.seed, index), so swimmer i's noise does not depend on the batch."""
    indices = np.atleast_1d(indices)
    if seeds is None:
        seeds = [(scene.noise.seed, int(i)) for i in indices]
    else:
        seeds = [int(s) for s in np.broadcast_to(np.asarray(seeds, dtype=object), indices.shape)]
    return np.array([np.random.SeedSequence(s).generate_state(1, np.uint64)[0] for s in seeds], dtype=np.uint64)


class Swimmers:
    """The state of a batch of ``batch`` flagella of one scene, and the integrator that steps it.

    Attributes: ``chain`` and ``field`` (the kernels' parameter bundles), ``pos``, ``vel``,
    ``vel_prev`` (B, N, 2), ``t``, ``c0``, ``theta`` (B,) (time in tau, C0 in 1/L, unwrapped
    polarity angle), and the health counters ``status``, ``newton_iters``, ``substeps``,
    ``max_strain`` (B,).
    """

    STATE = State._fields
    COUNTERS = ("max_strain", "status", "newton_iters", "substeps")

    def __init__(self, scene: Scene, batch: int = 1):
        self.scene, self.batch = scene, int(batch)
        self.chain = chain_from_scene(scene)
        self.field = field_from_scene(scene, self.batch)
        self.integrator = scene.integrator.kind
        self.noise = Noise(scene.noise.rotational_diffusion)
        self._kernels = ((verlet_advance_serial, verlet_advance) if self.integrator == "verlet"
                         else (implicit_advance_serial, implicit_advance))   # (serial, parallel)
        self._check_verlet_step(scene.integrator.steps_per_beat)
        self.steps_per_beat = steps_per_beat(scene, self.chain)
        ini = scene.initial
        self.reset(np.full(self.batch, ini.theta), np.tile([ini.x, ini.y], (self.batch, 1)))

    # -- set-up -------------------------------------------------------------------------------
    def _check_verlet_step(self, requested: int | None) -> None:
        """SceneError if a requested verlet step exceeds this flagellum's stability bound."""
        if self.integrator == "verlet" and requested is not None:
            bound = verlet_dt_bound(self.chain)
            minimum = math.ceil(1.0 / bound)
            if requested < minimum:
                raise SceneError(
                    f"integrator.steps_per_beat = {requested}: the verlet step dt = {1 / requested:.3g} tau "
                    f"exceeds the stability bound sqrt(m / (4k + 16 kappa/b^3)) = {bound:.3g} tau of this "
                    f"flagellum (k = {self.chain.k:.4g}, m = {self.chain.mass:.3g}); allowed: >= {minimum}")

    def reset(self, theta, xy, which=None, seeds=None):
        """Straight rods at angles theta (B,) and centres xy (B, 2), at t = 0; ``which`` a mask or
        indices (C0 is left as it is). ``seeds`` (one int per swimmer reset) start their noise
        streams; by default swimmer i's stream is drawn from (noise.seed, i)."""
        c = self.chain
        rods = np.stack([straight_rod(c.n, c.b, th, x, y) for th, (x, y) in zip(np.atleast_1d(theta), np.atleast_2d(xy))])
        if which is None:
            self.pos = rods
            self.vel = np.zeros_like(rods)
            self.vel_prev = np.zeros_like(rods)
            self.t = np.zeros(self.batch)
            self.c0 = np.full(self.batch, self.scene.flagellum.c0)
            self.theta = np.asarray(theta, dtype=float).copy()
            self.status = np.zeros(self.batch, dtype=np.int64)
            self.newton_iters = np.zeros(self.batch, dtype=np.int64)
            self.substeps = np.zeros(self.batch, dtype=np.int64)  # backward-Euler fallbacks (implicit)
            self.max_strain = np.zeros(self.batch)  # largest |l - b| / b seen at any sample since reset
            self.rng = np.zeros(self.batch, dtype=np.uint64)     # unused without noise
            if self.noise.rotational_diffusion > 0.0:
                self.rng[:] = noise_streams(self.scene, np.arange(self.batch), seeds)
        else:
            self.pos[which] = rods
            self.vel[which] = 0.0
            self.vel_prev[which] = 0.0
            self.t[which] = 0.0
            self.theta[which] = np.asarray(theta, dtype=float)
            self.status[which] = OK
            self.max_strain[which] = 0.0
            if self.noise.rotational_diffusion > 0.0:
                self.rng[which] = noise_streams(self.scene, np.arange(self.batch)[which], seeds)

    @property
    def dt(self) -> float:
        return 1.0 / self.steps_per_beat

    # -- the field ----------------------------------------------------------------------------
    def set_direction(self, which, angles) -> None:
        """Point the gradient of the swimmers ``which`` along ``angles`` (rad from +x)."""
        angles = np.asarray(angles, dtype=float)
        self.field.params["dx"][which] = np.cos(angles)
        self.field.params["dy"][which] = np.sin(angles)

    def set_landscape(self, which, seeds) -> None:
        """Give the swimmers ``which`` (indices) new grids made by the scene's generator with
        ``seeds`` (one int each); the first call gives every swimmer a grid of its own."""
        fld = self.scene.field
        if fld.kind != "grid" or fld.grid_file:
            raise SceneError("set_landscape: needs field.kind = 'grid' with a generator (no field.grid_file)")
        if self.field.grids.shape[0] != self.batch:
            grids = np.ascontiguousarray(np.repeat(self.field.grids[:1], self.batch, axis=0))
            self.field = self.field._replace(grids=grids)
            self.field.params["grid"] = np.arange(self.batch)
        for i, seed in zip(np.atleast_1d(which), np.atleast_1d(seeds)):
            self.field.grids[int(i)] = scene_grid(fld, int(seed))

    def log_viscosity(self, xy: np.ndarray, idx=None, t=None) -> np.ndarray:
        """ln(eta / eta0) at points xy (M, 2), point j in the field of swimmer idx[j] (default: of
        swimmer j) at time t[j] (default: that swimmer's present time). A comoving field is eta0 at
        the swimmer's own centre, so its ln eta there is 0."""
        xy = np.ascontiguousarray(xy, dtype=float).reshape(-1, 2)
        idx = np.arange(len(xy)) if idx is None else np.asarray(idx, dtype=np.intp).reshape(len(xy))
        t = self.t[idx] if t is None else np.ascontiguousarray(np.broadcast_to(t, idx.shape), dtype=float)
        out = np.empty(len(xy))
        log_viscosity_points(self.field, idx, t, xy, out)
        return out

    def log_viscosity_grid(self, i: int, xs: np.ndarray, ys: np.ndarray, centre) -> np.ndarray:
        """ln(eta / eta0) (len(ys), len(xs)) on the grid xs x ys in the field of swimmer i at its
        present time, whose centre (for a comoving field) is ``centre``."""
        out = np.empty((len(ys), len(xs)))
        log_viscosity_grid(self.field, int(i), float(self.t[int(i)]), np.ascontiguousarray(xs, dtype=float),
                           np.ascontiguousarray(ys, dtype=float), float(centre[0]), float(centre[1]), out)
        return out

    @property
    def uniform_field(self) -> bool:
        return self.scene.field.kind == "uniform"

    # -- failures -----------------------------------------------------------------------------
    def failure_reason(self, i: int) -> str:
        """Why swimmer i stopped (its status), in words."""
        return status_reason(self.status[i])

    # -- stepping -----------------------------------------------------------------------------
    def _call(self, n_samples: int, steps_per_sample: int) -> Record:
        rec = Record(np.full((self.batch, n_samples), np.nan), np.full((self.batch, n_samples, 2), np.nan),
                     self.max_strain, self.status, self.newton_iters, self.substeps)
        state = State(self.pos, self.vel, self.vel_prev, self.t, self.c0, self.theta, self.rng)
        kernel = self._kernels[self.batch > 1 and parallel_allowed()]
        kernel(self.chain, self.field, self.noise, Steps(self.dt, n_samples, steps_per_sample), state, rec)
        return rec

    def warm_up(self) -> float:
        """Compile the kernel for this scene (on a throw-away copy); returns the seconds it took."""
        t0 = time.perf_counter()
        names = self.STATE + self.COUNTERS
        saved = {name: getattr(self, name).copy() for name in names}
        self._call(1, 1)
        for name, value in saved.items():
            getattr(self, name)[...] = value
        return time.perf_counter() - t0

    def advance(self, beats: int, samples_per_beat: int | None = None, raise_on_divergence: bool = True,
                mask: np.ndarray | None = None, warn_substeps: bool = True) -> Samples:
        """Step ``beats`` beats in one compiled call, recording samples_per_beat samples per beat
        (default run.samples_per_beat; it must divide steps_per_beat).

        ``mask`` (B,) bool steps only those swimmers (the others keep their state and get NaN
        samples). Substeps of the implicit integrator raise a SubdividedStepWarning unless
        ``warn_substeps`` is False (``substeps`` counts them either way).
        """
        samples_per_beat = samples_per_beat or self.scene.run.samples_per_beat
        sps, rem = divmod(self.steps_per_beat, samples_per_beat)
        if rem or sps == 0:
            raise ValueError(f"samples_per_beat = {samples_per_beat} must divide steps_per_beat = "
                             f"{self.steps_per_beat}")
        ns = beats * samples_per_beat
        t_start = self.t.copy()
        subs_before = int(self.substeps.sum())
        skip = None
        if mask is not None and not np.all(mask):
            skip = ~np.asarray(mask, dtype=bool) & (self.status == OK)
            self.status[skip] = SKIPPED            # the kernels leave swimmers with status != OK alone
        # No more threads than running swimmers: a parallel region waits at its barrier for idle
        # threads too, which costs milliseconds per call when the cores are busy. Results do not
        # depend on it (each swimmer is integrated serially by one thread).
        threads = numba.get_num_threads()
        use = max(1, min(threads, int(np.count_nonzero(self.status == OK))))
        try:
            if use != threads:
                numba.set_num_threads(use)
            rec = self._call(ns, sps)
        finally:
            if use != threads:
                numba.set_num_threads(threads)
            if skip is not None:
                self.status[skip] = OK
        bad = np.flatnonzero(self.status != OK)
        if bad.size and raise_on_divergence:     # the failure is the news, not its substeps
            beat = float(np.max(self.t[bad]))
            raise SimulationDiverged(math.floor(beat), self.failure_reason(bad[0]), bad)
        subs = int(self.substeps.sum()) - subs_before
        if subs and warn_substeps:
            warnings.warn(f"implicit integrator: {subs} backward-Euler substeps taken where a step of "
                          f"dt = {self.dt:.3g} tau did not converge; raise integrator.steps_per_beat "
                          f"for accuracy", SubdividedStepWarning, stacklevel=2)
        times = t_start[0] + (np.arange(ns) + 1) / samples_per_beat
        return Samples(times, rec.theta, rec.com, samples_per_beat)

    def beat_summary(self, samples: Samples, idx: np.ndarray) -> dict[str, np.ndarray]:
        """The beat just advanced, for the swimmers idx: ``theta`` (mean over the beat's samples),
        ``cos`` and ``sin`` of it, ``x``, ``y`` (the last centre of mass), ``log_eta`` there, and
        ``ok`` (bool: running, and all of these finite)."""
        out = np.empty((len(idx), len(SUMMARY_COLUMNS)))
        beat_summary(self.field, self.t, samples.theta, samples.com, self.status, np.asarray(idx, dtype=np.intp), out)
        cols = {name: out[:, j] for j, name in enumerate(SUMMARY_COLUMNS)}
        cols["ok"] = cols["ok"] > 0.5
        return cols

    def shapes(self, samples: int = 32) -> np.ndarray:
        """Bead positions at ``samples`` equally spaced times over the next beat, (samples, B, N, 2).

        The beat's steps are split as evenly as whole steps allow (exactly even when samples divides
        steps_per_beat)."""
        out = []
        edges = np.round(np.linspace(0, self.steps_per_beat, samples + 1)).astype(int)
        for steps in np.diff(edges):
            out.append(self.pos.copy())
            if steps:
                self._call(1, int(steps))
            if np.any(self.status != OK):
                raise SimulationDiverged(math.floor(float(self.t.max())), "while recording shapes",
                                         np.flatnonzero(self.status != OK))
        return np.stack(out)
