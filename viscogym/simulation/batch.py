"""What every model of a batch of swimmers shares: the field, the samples, stepping beat by beat.

:class:`SwimmerBatch` holds the viscosity field of a batch (its direction per swimmer, ln eta
anywhere) and the health counters, and steps beat by beat with masks and divergence reports; a
model (the bead chain :class:`~viscogym.simulation.swimmers.Swimmers`, the orientation model
:class:`~viscogym.simulation.orientation.OrientationSwimmers`) supplies the compiled call
``_call(n_samples, steps_per_sample, per_step)``, ``reset`` and ``steps_per_beat``. Positions in L, time in tau.
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numba
import numpy as np

from viscogym.physics.fields import log_viscosity_grid, log_viscosity_points
from viscogym.physics.params import Record
from viscogym.physics.sampling import OK, SKIPPED, SUMMARY_COLUMNS, beat_summary
from viscogym.simulation.errors import SimulationDiverged, SubdividedStepWarning, status_reason
from viscogym.simulation.landscapes import scene_grid
from viscogym.simulation.scene import Scene, SceneError


LANDSCAPE_MEMORY_LIMIT = 4 * 2**30
"""Largest memory (bytes) the per-swimmer landscape grids of a batch may take (one grid each)."""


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


MAX_BATCH = 1 << 20
"""Most swimmers of one batch (the bead-step work limit of the scene applies as well)."""


def checked_batch(scene: Scene, batch) -> int:
    """``batch`` as the number of swimmers of ``scene``: a whole number from 1 to MAX_BATCH whose
    beat stays within the scene's work limit (the implicit chain: beads x steps per beat x swimmers);
    SceneError with one line otherwise."""
    if isinstance(batch, bool) or not isinstance(batch, (int, np.integer)) or not 1 <= batch <= MAX_BATCH:
        raise SceneError(f"batch = {batch!r}: expected a whole number of swimmers from 1 to {MAX_BATCH:,}")
    if scene.model.kind == "bead-chain":
        from viscogym.simulation.scene import beat_work_error

        error = beat_work_error(scene, swimmers=int(batch))
        if error:
            raise SceneError(error)
    return int(batch)


def start_arrays(theta, xy, batch: int, which=None) -> tuple[np.ndarray, np.ndarray]:
    """(theta (count,), xy (count, 2)) as float arrays: one angle (rad) and one centre (L) per swimmer
    reset (``count``: all ``batch`` swimmers, or those of the mask or indices ``which``), all finite;
    ValueError with one line naming theta or xy and the shape expected."""
    count = batch if which is None else len(np.arange(batch)[which])
    try:
        theta = np.asarray(theta, dtype=float).reshape(-1)
        xy = np.asarray(xy, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"reset: theta and xy must be real numbers (theta ({count},) in rad, xy ({count}, 2) "
                         "in L)") from None
    if theta.shape != (count,):
        raise ValueError(f"reset: theta of shape {theta.shape}; expected ({count},), one angle per swimmer reset")
    if xy.shape != (count, 2):
        xy = xy.reshape(-1, 2) if xy.size == 2 * count else xy
        if xy.shape != (count, 2):
            raise ValueError(f"reset: xy of shape {np.shape(xy)}; expected ({count}, 2), one centre per swimmer reset")
    if not (np.isfinite(theta).all() and np.isfinite(xy).all()):
        raise ValueError("reset: theta and xy must be finite")
    return theta, xy


SAMPLE_MEMORY_LIMIT = 2 * 2**30
"""Most bytes of samples one ``advance`` call records (theta and the centre: 24 bytes per sample)."""


def checked_advance(beats, samples_per_beat: int, batch: int, mask) -> tuple[int, np.ndarray | None]:
    """(beats, mask) of an ``advance`` call, checked: a whole number of beats >= 1 whose samples fit in
    SAMPLE_MEMORY_LIMIT, and a bool mask of one value per swimmer (or None); one-line errors otherwise."""
    if isinstance(beats, bool) or not isinstance(beats, (int, np.integer)) or beats < 1:
        raise ValueError(f"advance: beats = {beats!r}; expected a whole number of beats >= 1")
    need = 24 * int(beats) * samples_per_beat * batch
    if need > SAMPLE_MEMORY_LIMIT:
        raise ValueError(f"advance: beats = {beats}: {batch} swimmer(s) x {beats} beats x {samples_per_beat} samples "
                         f"would take {need / 2**30:.3g} GiB; allowed: at most "
                         f"{SAMPLE_MEMORY_LIMIT // (24 * samples_per_beat * batch):,} beats per call")
    if mask is not None:
        mask = np.asarray(mask)
        if mask.dtype != bool or mask.shape != (batch,):
            raise ValueError(f"advance: mask of {mask.dtype} {mask.shape}; expected bool ({batch},), one per swimmer")
    return int(beats), mask


class SwimmerBatch:
    """The field, health counters and beat-by-beat stepping of a batch of ``batch`` swimmers of one
    scene. Attributes: ``scene``, ``batch``, ``field`` (the kernels' bundle), ``t``, ``c0``,
    ``theta`` (B,) and the counters ``status``, ``newton_iters``, ``substeps``, ``max_strain`` (B,)."""

    scene: Scene
    batch: int
    steps_per_beat: int
    tolerance_error: float | None = None
    """With integrator.tolerance (the bead chain): the pilot's error estimate at steps_per_beat."""

    def _call(self, n_samples: int, steps_per_sample: int, per_step: int = 1) -> Record:
        """One compiled call: n_samples samples, each after steps_per_sample steps (the model's)."""
        raise NotImplementedError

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
            need = self.batch * self.field.grids[0].nbytes
            if need > LANDSCAPE_MEMORY_LIMIT:   # estimated before it is allocated
                raise SceneError(f"{self.batch} swimmers x field.nodes = {fld.nodes} landscapes: {need / 2**30:.1f} GiB "
                                 f"of grids; allowed: at most {LANDSCAPE_MEMORY_LIMIT / 2**30:g} GiB (fewer envs, "
                                 "or fewer field.nodes)")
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

    # -- stepping ---------------------------------------------------------------------------
    def sampling(self, samples_per_beat: int) -> tuple[int, int]:
        """(steps per sample, samples per step) of a run recording ``samples_per_beat`` per beat:
        samples_per_beat must divide steps_per_beat (the orientation model also takes the converse)."""
        sps, rem = divmod(self.steps_per_beat, samples_per_beat)
        if rem or sps == 0:
            raise ValueError(f"samples_per_beat = {samples_per_beat} must divide steps_per_beat = "
                             f"{self.steps_per_beat}")
        return sps, 1

    def advance(self, beats: int, samples_per_beat: int | None = None, raise_on_divergence: bool = True,
                mask: np.ndarray | None = None, warn_substeps: bool = True) -> Samples:
        """Step ``beats`` beats in one compiled call, recording samples_per_beat samples per beat
        (default run.samples_per_beat; it must divide steps_per_beat).

        ``mask`` (B,) bool steps only those swimmers (the others keep their state and get NaN
        samples). Substeps of the implicit integrator raise a SubdividedStepWarning unless
        ``warn_substeps`` is False (``substeps`` counts them either way).
        """
        samples_per_beat = samples_per_beat or self.scene.run.samples_per_beat
        sps, per_step = self.sampling(samples_per_beat)
        beats, mask = checked_advance(beats, samples_per_beat, self.batch, mask)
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
            rec = self._call(ns, sps, per_step)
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
