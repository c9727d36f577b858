"""Run a scene: a batch of flagella stepped beat by beat by one of the integrators.

Positions in L, time in tau. A swimmer that tears (bond strain) or produces non-finite numbers
raises :class:`SimulationDiverged` naming the beat and the reason; nothing returns NaN.
"""
from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass, field

import numba
import numpy as np

from .params import Physics
from .recording import OK, STATUS_REASONS, STRAIN_LIMIT

SKIPPED = -1  # status of a swimmer masked out of one advance() call
from .scene import Scene, SceneError
from .implicit import implicit_advance
from .verlet import verlet_advance

IMPLICIT_DEFAULT_STEPS = 128  # Omega1 within 1 % of converged at N = 20..80 (viscogym bench)


class SubdividedStepWarning(RuntimeWarning):
    """The implicit integrator retook some steps as substeps (it says how many)."""


class SimulationDiverged(RuntimeError):
    """The integration failed; ``beat`` and ``reason`` say when and why, ``swimmers`` which ones."""

    def __init__(self, beat: float, reason: str, swimmers):
        self.beat, self.reason, self.swimmers = beat, reason, list(swimmers)
        super().__init__(f"simulation diverged in beat {beat:.0f} (swimmers {self.swimmers}): {reason}")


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


@dataclass
class Swimmers:
    """The state of a batch of B flagella of one scene, and the integrator that steps it."""
    scene: Scene
    batch: int = 1
    phys: Physics = field(init=False)
    steps_per_beat: int = field(init=False)

    def __post_init__(self):
        self.phys = Physics.from_scene(self.scene)
        self.integrator = self.scene.integrator.kind
        spb = self.scene.run.samples_per_beat
        # every recorded sample falls on a step: steps per beat are a multiple of the samples
        self.steps_per_beat = spb * math.ceil(self._choose_steps_per_beat(self.scene.integrator.steps_per_beat) / spb)
        self.fpar = np.tile(self.phys.field_array(), (self.batch, 1))  # (B, 4), per swimmer
        ini = self.scene.initial
        self.reset(np.full(self.batch, ini.theta), np.tile([ini.x, ini.y], (self.batch, 1)))

    # -- set-up -------------------------------------------------------------------------------
    def _choose_steps_per_beat(self, requested: int | None) -> int:
        if self.integrator == "verlet":
            bound = self.phys.verlet_dt_bound()
            minimum = math.ceil(1.0 / bound)
            if requested is None:
                return 2 * minimum
            if requested < minimum:
                raise SceneError(
                    f"integrator.steps_per_beat = {requested}: the verlet step dt = {1 / requested:.3g} tau "
                    f"exceeds the stability bound sqrt(m / (4k + 16 kappa/b^3)) = {bound:.3g} tau of this "
                    f"flagellum (k = {self.phys.k:.4g}, m = {self.phys.mass:.3g}); allowed: >= {minimum}")
            return requested
        return IMPLICIT_DEFAULT_STEPS if requested is None else requested

    def reset(self, theta, xy, which=None):
        """Straight rods at angles theta (B,) and centres xy (B, 2), at t = 0; ``which`` a mask or indices."""
        p = self.phys
        rods = np.stack([straight_rod(p.n, p.b, th, x, y) for th, (x, y) in zip(np.atleast_1d(theta), np.atleast_2d(xy))])
        if which is None:
            self.pos = rods
            self.vel = np.zeros_like(rods)
            self.vel_prev = np.zeros_like(rods)
            self.t = np.zeros(self.batch)
            self.c0 = np.full(self.batch, p.c0)
            self.theta = np.asarray(theta, dtype=float).copy()
            self.status = np.zeros(self.batch, dtype=np.int64)
            self.newton_iters = np.zeros(self.batch, dtype=np.int64)
            self.substeps = np.zeros(self.batch, dtype=np.int64)  # backward-Euler fallbacks (implicit)
            self.max_strain = np.zeros(self.batch)  # largest |l - b| / b seen at any sample since reset
        else:
            self.pos[which] = rods
            self.vel[which] = 0.0
            self.vel_prev[which] = 0.0
            self.t[which] = 0.0
            self.theta[which] = np.asarray(theta, dtype=float)
            self.status[which] = OK
            self.max_strain[which] = 0.0

    @property
    def dt(self) -> float:
        return 1.0 / self.steps_per_beat

    # -- stepping -----------------------------------------------------------------------------
    def _kernel(self, n_samples, steps_per_sample, out_theta, out_com):
        p = self.phys
        if self.integrator == "verlet":
            verlet_advance(p.field_kind, self.pos, self.vel, self.t, self.c0, self.fpar, p.ac, p.omega,
                           p.q, p.b, p.k, p.kappa, p.xi_perp, p.xi_par, p.mass, self.dt, n_samples,
                           steps_per_sample, self.theta, out_theta, out_com, self.max_strain, self.status)
        else:
            implicit_advance(p.field_kind, self.pos, self.vel, self.vel_prev, self.t, self.c0, self.fpar, p.ac, p.omega,
                             p.q, p.b, p.k, p.kappa, p.xi_perp, p.xi_par, self.dt, n_samples,
                             steps_per_sample, self.theta, out_theta, out_com, self.max_strain, self.status,
                             self.newton_iters, self.substeps)

    def warm_up(self) -> float:
        """Compile the kernel for this scene (on a throw-away copy); returns the seconds it took."""
        t0 = time.perf_counter()
        names = ("pos", "vel", "vel_prev", "t", "theta", "status", "max_strain", "newton_iters", "substeps")
        saved = {name: getattr(self, name).copy() for name in names}
        self._kernel(1, 1, np.empty((self.batch, 1)), np.empty((self.batch, 1, 2)))
        for name, value in saved.items():
            setattr(self, name, value)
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
        out_theta = np.full((self.batch, ns), np.nan)
        out_com = np.full((self.batch, ns, 2), np.nan)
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
            self._kernel(ns, sps, out_theta, out_com)
        finally:
            if use != threads:
                numba.set_num_threads(threads)
            if skip is not None:
                self.status[skip] = OK
        subs = int(self.substeps.sum()) - subs_before
        if subs and warn_substeps:
            warnings.warn(f"implicit integrator: {subs} backward-Euler substeps taken where a step of "
                          f"dt = {self.dt:.3g} tau did not converge; raise integrator.steps_per_beat "
                          f"for accuracy", SubdividedStepWarning, stacklevel=2)
        bad = np.flatnonzero(self.status != OK)
        if bad.size and raise_on_divergence:
            beat = float(np.max(self.t[bad]))
            code = int(self.status[bad[0]])
            reason = STATUS_REASONS[code]
            if code == 2:
                reason += f" ({STRAIN_LIMIT:.0%} of b)"
            raise SimulationDiverged(math.floor(beat), reason, bad)
        times = t_start[0] + (np.arange(ns) + 1) / samples_per_beat
        return Samples(times, out_theta, out_com, samples_per_beat)

    def shapes(self, samples: int = 32) -> np.ndarray:
        """Bead positions at ``samples`` equally spaced times over the next beat, (samples, B, N, 2).

        The beat's steps are split as evenly as whole steps allow (exactly even when samples divides
        steps_per_beat)."""
        out = []
        edges = np.round(np.linspace(0, self.steps_per_beat, samples + 1)).astype(int)
        for steps in np.diff(edges):
            out.append(self.pos.copy())
            if steps:
                self._kernel(1, int(steps), np.empty((self.batch, 1)), np.empty((self.batch, 1, 2)))
            if np.any(self.status != OK):
                raise SimulationDiverged(math.floor(float(self.t.max())), "while recording shapes",
                                         np.flatnonzero(self.status != OK))
        return np.stack(out)
