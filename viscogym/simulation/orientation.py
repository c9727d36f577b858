"""A batch of swimmers of the orientation model (``model.kind = "spp"``), with the interface of the bead chain's.

:class:`OrientationSwimmers` moves each swimmer's centre and polarity angle with the rates the bead
chain of the same flagellum was measured to have (:mod:`viscogym.simulation.rates`,
:mod:`viscogym.physics.orientation`): no beads, no beat, about a thousand times less work per beat.
It has the field, samples and stepping of every model (:class:`~viscogym.simulation.batch.SwimmerBatch`),
so the environments and measurements run on it unchanged. ``pos`` is a straight rod along the
polarity, for drawing. Positions in L, time in tau.
"""
from __future__ import annotations

import math
import time

import numpy as np

from viscogym.physics.orientation import orientation_advance, orientation_advance_serial
from viscogym.physics.params import Noise, Orientation, Record, Steps
from viscogym.simulation.batch import SwimmerBatch, checked_batch, noise_streams, start_arrays
from viscogym.simulation.chain import chain_from_scene
from viscogym.simulation.model import field_from_scene
from viscogym.simulation.rates import find_table, table_rates
from viscogym.simulation.scene import Scene, SceneError
from viscogym.simulation.swimmers import Swimmers
from viscogym.simulation.threads import parallel_allowed


class OrientationSwimmers(SwimmerBatch):
    """``batch`` swimmers of the orientation model of ``scene`` (its flagellum's calibration table).

    Attributes: ``xy`` (B, 2) centres, ``theta``, ``t``, ``c0`` (B,), ``rates`` (the table),
    ``steps_per_beat`` (:func:`spp_steps_per_beat`), and the counters of every model (``status``;
    ``newton_iters``, ``substeps`` and ``max_strain`` stay 0).
    """

    STATE = ("xy", "theta", "t", "c0", "rng", "fresh")
    integrator = "spp"
    COUNTERS = ("max_strain", "status", "newton_iters", "substeps")

    def __init__(self, scene: Scene, batch: int = 1):
        self.scene, self.batch = scene, checked_batch(scene, batch)
        self.chain = chain_from_scene(scene)            # the drawn rod's beads
        self.field = field_from_scene(scene, self.batch)
        self.noise = Noise(scene.noise.rotational_diffusion)
        self.table = find_table(scene)
        self.rates = table_rates(self.table, scene)
        self.steps_per_beat = spp_steps_per_beat(scene)
        ini = scene.initial
        self.reset(np.full(self.batch, ini.theta), np.tile([ini.x, ini.y], (self.batch, 1)))

    def reset(self, theta, xy, which=None, seeds=None):
        """Swimmers at angles theta (B,) and centres xy (B, 2), at t = 0; ``which`` a mask or indices
        (C0 is left as it is); ``seeds`` start their noise streams (as :meth:`Swimmers.reset`)."""
        theta, xy = start_arrays(theta, xy, self.batch, which)
        if which is None:
            self.xy = xy.copy()
            self.theta = theta.copy()
            self.t = np.zeros(self.batch)
            self.c0 = np.full(self.batch, self.scene.flagellum.c0)
            self.status = np.zeros(self.batch, dtype=np.int64)
            self.newton_iters = np.zeros(self.batch, dtype=np.int64)
            self.substeps = np.zeros(self.batch, dtype=np.int64)
            self.max_strain = np.zeros(self.batch)
            self.rng = np.zeros(self.batch, dtype=np.uint64)
            self.fresh = np.ones(self.batch, dtype=np.int64)
            if self.noise.rotational_diffusion > 0.0:
                self.rng[:] = noise_streams(self.scene, np.arange(self.batch), seeds)
        else:
            self.xy[which] = xy
            self.theta[which] = theta
            self.t[which] = 0.0
            self.fresh[which] = 1
            self.status[which] = 0
            if self.noise.rotational_diffusion > 0.0:
                self.rng[which] = noise_streams(self.scene, np.arange(self.batch)[which], seeds)

    @property
    def pos(self) -> np.ndarray:
        """(B, N, 2): a straight rod of length L along each polarity, centred on the swimmer (drawing only)."""
        offs = ((self.chain.n - 1) / 2.0 - np.arange(self.chain.n)) * self.chain.b
        direction = np.stack([np.cos(self.theta), np.sin(self.theta)], axis=-1)
        return self.xy[:, None, :] + offs[None, :, None] * direction[:, None, :]

    def sampling(self, samples_per_beat: int) -> tuple[int, int]:
        """As the chain's, or with fewer steps than samples per beat: samples_per_beat / steps_per_beat
        samples per step, along its straight line."""
        if self.steps_per_beat < samples_per_beat and samples_per_beat % self.steps_per_beat == 0:
            return 1, samples_per_beat // self.steps_per_beat
        return super().sampling(samples_per_beat)

    def _call(self, n_samples: int, steps_per_sample: int, per_step: int = 1) -> Record:
        rec = Record(np.full((self.batch, n_samples), np.nan), np.full((self.batch, n_samples, 2), np.nan),
                     self.max_strain, self.status, self.newton_iters, self.substeps)
        state = Orientation(self.xy, self.theta, self.t, self.c0, self.rng, self.fresh)
        kernel = orientation_advance if self.batch > 1 and parallel_allowed() else orientation_advance_serial
        kernel(self.rates, self.field, self.noise, Steps(self.dt, n_samples, steps_per_sample), state, rec, per_step)
        return rec

    def warm_up(self) -> float:
        """Compile the kernel for this scene (on a throw-away copy); returns the seconds it took."""
        t0 = time.perf_counter()
        saved = {name: getattr(self, name).copy() for name in self.STATE + self.COUNTERS}
        self._call(1, 1)
        for name, value in saved.items():
            getattr(self, name)[...] = value
        return time.perf_counter() - t0

    def shapes(self, samples: int = 32) -> np.ndarray:
        raise SceneError("model.kind = 'spp': the orientation model has no beat shapes (use the bead chain)")


def spp_steps_per_beat(scene: Scene) -> int:
    """The orientation model's midpoint steps per beat: model.steps_per_beat, rounded up to a
    multiple of run.samples_per_beat, or below it to the nearest divisor of it (the samples then
    fall along the steps: 4 steps of 8 samples each at the default 4 steps and 32 samples)."""
    steps, spb = scene.model.steps_per_beat, scene.run.samples_per_beat
    if steps >= spb:
        return spb * math.ceil(steps / spb)
    return min(d for d in range(steps, spb + 1) if spb % d == 0)


def make_swimmers(scene: Scene, batch: int = 1, steps_for_tolerance=None):
    """The batch of ``scene``'s model: :class:`~viscogym.simulation.swimmers.Swimmers` (the bead
    chain, given ``steps_for_tolerance`` for a scene with integrator.tolerance) or
    :class:`OrientationSwimmers` (``model.kind = "spp"``)."""
    if scene.model.kind == "spp":
        return OrientationSwimmers(scene, batch)
    return Swimmers(scene, batch, steps_for_tolerance=steps_for_tolerance)
