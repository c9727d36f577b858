"""A batch of flagella of one scene (the bead chain), stepped beat by beat by one of the integrators.

:class:`Swimmers` owns the chain's state and calls the integrator's kernel; the field, the samples
and the beat-by-beat stepping are those of every model (:mod:`viscogym.simulation.batch`).
Everything above this layer talks to it, never to the kernels. Positions in L,
time in tau. A swimmer that tears (bond strain) or produces non-finite numbers raises
:class:`SimulationDiverged` naming the beat and the reason; nothing returns NaN.
"""
from __future__ import annotations

import math
import time

import numpy as np

from viscogym.physics.batched import batched_advance, batched_advance_serial
from viscogym.physics.implicit import START_STEPS, implicit_advance, implicit_advance_serial
from viscogym.physics.params import Noise, Record, State, Steps
from viscogym.physics.sampling import OK
from viscogym.physics.verlet import verlet_advance, verlet_advance_serial
from viscogym.simulation.batch import Samples, SwimmerBatch, checked_batch, noise_streams, start_arrays
from viscogym.simulation.errors import SimulationDiverged, SubdividedStepWarning
from viscogym.simulation.chain import IMPLICIT_DEFAULT_STEPS, chain_from_scene, steps_per_beat, verlet_dt_bound
from viscogym.simulation.model import field_from_scene
from viscogym.simulation.scene import Scene, SceneError
from viscogym.simulation.threads import parallel_allowed


__all__ = ["Samples", "Swimmers", "SimulationDiverged", "SubdividedStepWarning", "straight_rod",
           "IMPLICIT_DEFAULT_STEPS"]


def straight_rod(n: int, b: float, theta: float, x: float, y: float) -> np.ndarray:
    """A straight chain with polarity angle theta (bead 0 ahead) and centre of mass (x, y)."""
    offs = ((n - 1) / 2.0 - np.arange(n)) * b
    return np.stack([x + offs * math.cos(theta), y + offs * math.sin(theta)], axis=-1)


class Swimmers(SwimmerBatch):
    """The state of a batch of ``batch`` flagella of one scene, and the integrator that steps it.

    Attributes: ``chain`` and ``field`` (the kernels' parameter bundles), ``pos``, ``vel``,
    ``vel_prev``, ``vel_prev2``, ``vel_prev3`` (B, N, 2), ``t``, ``c0``, ``theta`` (B,) (time in
    tau, C0 in 1/L, unwrapped polarity angle), and the health counters ``status``,
    ``newton_iters``, ``substeps``, ``max_strain`` (B,).

    ``kernel`` picks the implicit integrator's kernel (the verlet one has a single kernel):
    ``"batched"`` (default, :mod:`viscogym.physics.batched`) integrates the swimmers in chunks of
    LANES SIMD lanes; ``"per-swimmer"`` (:mod:`viscogym.physics.implicit`) one swimmer at a time.
    Both give the same results bit for bit; they differ in speed only. A scene that asks its
    accuracy as ``integrator.tolerance`` needs ``steps_for_tolerance(scene) -> (steps per beat,
    estimated error)``, the pilot measurement of :func:`viscogym.analysis.measure.steps_for_tolerance`.
    """

    STATE = State._fields
    COUNTERS = ("max_strain", "status", "newton_iters", "substeps")

    KERNELS = {"batched": (batched_advance_serial, batched_advance),
               "per-swimmer": (implicit_advance_serial, implicit_advance)}
    """The implicit integrator's kernels by name: (serial, parallel)."""

    def __init__(self, scene: Scene, batch: int = 1, kernel: str = "batched", steps_for_tolerance=None):
        self.scene, self.batch = scene, checked_batch(scene, batch)
        self.chain = chain_from_scene(scene)
        self.field = field_from_scene(scene, self.batch)
        self.integrator = scene.integrator.kind
        self.noise = Noise(scene.noise.rotational_diffusion)
        self._kernels = (verlet_advance_serial, verlet_advance)   # (serial, parallel); implicit: use_kernel
        self.use_kernel(kernel)
        self.bdf_order = scene.bdf_order
        self._check_verlet_step(scene.integrator.steps_per_beat)
        self.steps_per_beat = steps_per_beat(scene, self.chain)
        if scene.integrator.tolerance is not None:
            if steps_for_tolerance is None:
                raise SceneError(f"integrator.tolerance = {scene.integrator.tolerance}: Swimmers need the step "
                                 "pilot, steps_for_tolerance=viscogym.analysis.measure.steps_for_tolerance "
                                 "(the environments and viscogym measure pass it), or integrator.steps_per_beat")
            self.steps_per_beat, self.tolerance_error = steps_for_tolerance(scene)
        ini = scene.initial
        self.reset(np.full(self.batch, ini.theta), np.tile([ini.x, ini.y], (self.batch, 1)))

    def use_kernel(self, kernel: str) -> None:
        """Step the implicit swimmers with another of :data:`KERNELS` from now on (the same bits; a
        benchmark's choice)."""
        if kernel not in self.KERNELS:
            raise ValueError(f"kernel = {kernel!r}: one of {', '.join(map(repr, self.KERNELS))}")
        self.kernel = kernel
        if self.integrator == "implicit":
            self._kernels = self.KERNELS[kernel]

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
        theta, xy = start_arrays(theta, xy, self.batch, which)
        rods = np.stack([straight_rod(c.n, c.b, th, x, y) for th, (x, y) in zip(theta, xy)])
        if which is None:
            self.pos = rods
            self.vel = np.zeros_like(rods)
            self.vel_prev = np.zeros_like(rods)
            self.vel_prev2 = np.zeros_like(rods)
            self.vel_prev3 = np.zeros_like(rods)
            self.t = np.zeros(self.batch)
            self.c0 = np.full(self.batch, self.scene.flagellum.c0)
            self.theta = np.asarray(theta, dtype=float).copy()
            self.status = np.zeros(self.batch, dtype=np.int64)
            self.newton_iters = np.zeros(self.batch, dtype=np.int64)
            self.substeps = np.zeros(self.batch, dtype=np.int64)  # backward-Euler fallbacks (implicit)
            self.max_strain = np.zeros(self.batch)  # largest |l - b| / b seen at any sample since reset
            self.rng = np.zeros(self.batch, dtype=np.uint64)     # unused without noise
            self.start = np.full(self.batch, START_STEPS, dtype=np.int64)   # the start from rest (implicit)
            if self.noise.rotational_diffusion > 0.0:
                self.rng[:] = noise_streams(self.scene, np.arange(self.batch), seeds)
        else:
            self.pos[which] = rods
            self.vel[which] = 0.0
            self.vel_prev[which] = 0.0
            self.vel_prev2[which] = 0.0
            self.vel_prev3[which] = 0.0
            self.t[which] = 0.0
            self.start[which] = START_STEPS
            self.theta[which] = np.asarray(theta, dtype=float)
            self.status[which] = OK
            self.max_strain[which] = 0.0
            if self.noise.rotational_diffusion > 0.0:
                self.rng[which] = noise_streams(self.scene, np.arange(self.batch)[which], seeds)

    # -- stepping -----------------------------------------------------------------------------
    def _call(self, n_samples: int, steps_per_sample: int, per_step: int = 1) -> Record:
        rec = Record(np.full((self.batch, n_samples), np.nan), np.full((self.batch, n_samples, 2), np.nan),
                     self.max_strain, self.status, self.newton_iters, self.substeps)
        state = State(*(getattr(self, name) for name in self.STATE))
        kernel = self._kernels[self.batch > 1 and parallel_allowed()]
        steps = Steps(self.dt, n_samples, steps_per_sample, self.bdf_order)
        kernel(self.chain, self.field, self.noise, steps, state, rec)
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
