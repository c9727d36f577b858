"""Passive measurements of a scene: the numbers ``viscogym measure`` reports.

A scene is run as a batch of straight rods (one per start angle), beat-averaged, and reduced to
rotation rate, Omega1, speed and beat amplitude (docs/conventions.md, "Measured quantities"). Units:
L = 1, tau = 1, angles in radians.
"""
from __future__ import annotations

import json
import math
import time
import warnings
from functools import cache, lru_cache

import numpy as np

from viscogym.analysis import fits as analysis
from viscogym.analysis.calibration import calibration_scene
from viscogym.analysis.tolerance import (PILOT_ALPHA, PILOT_BEATS, PILOT_TRANSIENT, RICHARDSON, choose_steps, ladder,
                                         pilot_c0s, pilot_sigmas, richardson)
from viscogym.simulation.scene import Scene, validate_scene
from viscogym.simulation import SceneError
from viscogym.simulation.tolerance import ToleranceWarning, tolerance_met
from viscogym.simulation.orientation import make_swimmers
from viscogym.simulation.swimmers import Samples, Swimmers

KEYS = ("omega_tau", "omega1_tau", "speed", "amplitude", "beats", "wall_s")
"""The keys of a measurement, in the order ``viscogym measure`` prints them."""

ERROR_KEYS = ("omega_tau_err", "omega1_tau_err", "speed_err")
"""The error estimates of :func:`resolution_error`, one per key of the motion."""




TURN_TOLERANCE = 0.5
"""Largest turn (rad) over the fit window for which Omega1 is reported without a warning. Omega1
takes the fitted mean rate for Omega1 alpha cos(theta_mid); for a heading that sweeps an angle D
at a steady pace the mean of cos is cos(theta_mid) sin(D/2) / (D/2), low by D^2 / 24: 1 % at 0.5 rad."""


class FitWarning(UserWarning):
    """A fitted quantity is not meaningful for this run (it says why and what to change)."""


AMPLITUDE_SAMPLES = 64
"""Snapshots over the extra beat that :func:`measure_angles` records for the beat amplitude
(``run.samples_per_beat`` instead when 64 does not divide the steps per beat)."""


def gradient_cosine(theta, direction: float = math.pi / 2):
    """cos of the angle between the polarity P (angle theta) and the perpendicular of the gradient.

    Omega = Omega0 + Omega1 alpha cos(theta - direction + pi/2); for the default gradient along +y
    (direction = pi/2) this is cos(theta).
    """
    return np.cos(np.asarray(theta, dtype=float) - direction + math.pi / 2)


def measure(scene: Scene, series: bool = False) -> dict:
    """Run ``scene`` (one swimmer at ``initial.theta``, ``initial.x/y``) and measure it.

    Returns a dict with the keys of :data:`KEYS` (see :func:`measure_angles`), plus
    ``rotational_diffusion`` for a scene with noise (:func:`rotational_diffusion`); with
    ``series=True`` also the per-beat series ``theta_beats``, ``com_beats`` and ``theta_mid``.
    """
    return measure_angles(scene, [scene.initial.theta], series=series)[0]


def measure_angles(scene: Scene, thetas, xy=None, series: bool = False) -> list[dict]:
    """Run one batch of swimmers starting at the angles ``thetas`` and measure each of them.

    xy (B, 2) are the start centres (default: ``initial.x/y`` for all). The kernel parallelises
    over the batch, so several angles cost about as much wall time as one on several cores.
    The kernel is compiled first (``warm_up``), then ``run.beats`` beats are simulated, then one
    more beat is recorded as snapshots for the amplitude. Each dict holds:

    - ``omega_tau``: rotation rate Omega tau, slope of the beat-averaged theta after
      ``run.transient`` beats (None if fewer than two beats are left to fit);
    - ``omega1_tau``: Omega / (alpha cos(theta_mid - direction + pi/2)) tau, theta_mid the
      beat-averaged angle at the middle of the fit window; None for a uniform or grid field,
      alpha = 0, or P exactly along the gradient;
    - ``speed``: centre-of-mass displacement per beat after the transient, L / tau (None if fewer
      than two beat ends are left);
    - ``amplitude``: A_b / L, half the peak-to-peak lateral excursion in the swimming frame;
    - ``beats``: beats simulated (``run.beats``, the amplitude beat not counted);
    - ``wall_s``: wall seconds of those beats for the whole batch (compile time and the amplitude
      beat excluded).

    With ``series=True`` each dict also has ``theta_beats`` (beat-averaged theta, one per beat),
    ``com_beats`` (centre of mass at the end of each beat, [x, y]) and ``theta_mid``.
    Raises :class:`viscogym.simulate.SimulationDiverged` if a swimmer tears.
    """
    thetas = np.atleast_1d(np.asarray(thetas, dtype=float))
    batch = thetas.shape[0]
    if xy is None:
        xy = np.tile([scene.initial.x, scene.initial.y], (batch, 1))
    xy = np.asarray(xy, dtype=float).reshape(batch, 2)
    check_memory(scene.run.beats, batch)
    swimmers = make_swimmers(scene, batch=batch, steps_for_tolerance=steps_for_tolerance)
    swimmers.warm_up()
    swimmers.reset(thetas, xy)
    theta_beats, ends, wall = run_beats(swimmers, scene.run.beats, scene.run.samples_per_beat)
    shapes = None                                 # the orientation model has no beat, so no amplitude
    if scene.model.kind == "bead-chain":
        n_shapes = AMPLITUDE_SAMPLES
        if swimmers.steps_per_beat % n_shapes:    # snapshots must fall on steps, over exactly one beat
            n_shapes = scene.run.samples_per_beat
        shapes = swimmers.shapes(n_shapes)
    return summarise_beats(scene, theta_beats, ends, shapes, wall, series=series)


def resolution_error(scene: Scene, result: dict) -> dict:
    """Error estimates of ``result`` (a :func:`measure` of ``scene``) from the time step: the scene is
    measured again at twice the steps per beat, and for these second-order integrators (BDF2, velocity
    Verlet, the orientation model's midpoint steps) the error of the first run is 4/3 of the
    difference (Richardson; 8/7 for BDF3). Keys :data:`ERROR_KEYS` (absolute, in the units of their
    quantity), None where the quantity is undefined or the scene is noisy (its noise is drawn per step, so the two
    runs differ by their noise, not by their resolution)."""
    if scene.noise.rotational_diffusion > 0.0:
        return dict.fromkeys(ERROR_KEYS)
    if scene.model.kind == "spp":
        from viscogym.simulation.orientation import spp_steps_per_beat

        finer = scene.with_overrides({"model.steps_per_beat": 2 * spp_steps_per_beat(scene)})
    elif scene.integrator.tolerance is not None:      # the steps the tolerance chose, then twice them
        steps = make_swimmers(scene, 1, steps_for_tolerance).steps_per_beat
        finer = scene.with_overrides({"integrator.tolerance": None, "integrator.steps_per_beat": 2 * steps})
    else:
        from viscogym.simulation.chain import steps_per_beat

        finer = scene.with_overrides({"integrator.steps_per_beat": 2 * steps_per_beat(scene)})
    factor = richardson(scene.bdf_order) if scene.model.kind != "spp" else RICHARDSON
    fine = measure(finer)
    out = {}
    for key in ("omega_tau", "omega1_tau", "speed"):
        a, b = result[key], fine[key]
        out[key + "_err"] = None if a is None or b is None else factor * abs(a - b)
    return out


MEMORY_LIMIT = 2 * 2**30
"""Bytes a measurement may keep (24 per swimmer and beat: the beat-averaged angle and the
centre of mass at each beat's end)."""

CALL_WORK = {"implicit": 2e6, "verlet": 3e7, "spp": 1e7}
"""Bead-steps (the orientation model: steps) per compiled call (about half a second of one core), so that a long run advances in
chunks: Ctrl-C stops it within about a second and a progress bar moves. The chunk depends on the
scene only, so a rerun splits the run identically (bit for bit)."""


def check_memory(beats: int, batch: int) -> None:
    """Refuse a measurement whose beat series would exceed :data:`MEMORY_LIMIT`."""
    need = 24 * beats * batch
    if need > MEMORY_LIMIT:
        raise SceneError(f"run.beats = {beats}: {batch} swimmer(s) x {beats} beats keep {need / 2**30:.2f} GiB of "
                         f"beat series, above the limit of {MEMORY_LIMIT / 2**30:.0f} GiB; allowed: run.beats <= "
                         f"{MEMORY_LIMIT // (24 * batch)}")


def chunk_beats(swimmers: Swimmers) -> int:
    """Beats per compiled call of a long run (see :data:`CALL_WORK`)."""
    beads = 1 if swimmers.integrator == "spp" else swimmers.chain.n
    work = swimmers.steps_per_beat * beads * swimmers.batch
    return max(1, int(CALL_WORK[swimmers.integrator] // work))


def run_beats(swimmers: Swimmers, beats: int, samples_per_beat: int):
    """Advance ``beats`` beats in chunks of :func:`chunk_beats`, keeping only the beat-averaged
    angle (B, beats) and the centre of mass at each beat's end (B, beats, 2); returns them with
    the wall seconds. A progress bar shows on a terminal for runs of more than one chunk."""
    from tqdm.auto import tqdm

    chunk = chunk_beats(swimmers)
    theta_beats = np.empty((swimmers.batch, beats))
    ends = np.empty((swimmers.batch, beats, 2))
    done, wall = 0, 0.0
    with tqdm(total=beats, unit="beat", disable=None if beats > chunk else True, leave=False) as bar:
        while done < beats:
            n = min(chunk, beats - done)
            t0 = time.perf_counter()
            samples = swimmers.advance(n, samples_per_beat)
            wall += time.perf_counter() - t0
            theta_beats[:, done:done + n] = analysis.beat_average(samples.theta, samples_per_beat)
            ends[:, done:done + n] = analysis.beat_end_values(samples.com, samples_per_beat)
            done += n
            bar.update(n)
    return theta_beats, ends, wall


def summarise(scene: Scene, samples: Samples, shapes: np.ndarray | None, wall_s: float,
              series: bool = False) -> list[dict]:
    """Reduce recorded ``samples`` (and one beat of ``shapes`` (S, B, N, 2)) to measurement dicts."""
    spb = samples.samples_per_beat
    return summarise_beats(scene, analysis.beat_average(samples.theta, spb), analysis.beat_end_values(samples.com, spb),
                           shapes, wall_s, series)


def summarise_beats(scene: Scene, theta_beats: np.ndarray, ends: np.ndarray, shapes: np.ndarray | None,
                    wall_s: float, series: bool = False) -> list[dict]:
    """Measurement dicts from the beat-averaged angles (B, beats), the centres of mass at the beat
    ends (B, beats, 2) and one beat of ``shapes`` (S, B, N, 2)."""
    transient = scene.run.transient
    batch, nbeats = theta_beats.shape
    if nbeats - transient >= 2:
        omega, theta_mid = analysis.rotation_rate(theta_beats, transient)
        speed = analysis.speed_from_beat_ends(ends, transient)
    else:
        omega = np.full(batch, np.nan)
        theta_mid = theta_beats[:, transient:].mean(axis=-1)
        speed = np.full(batch, np.nan)
    fld = scene.field
    if fld.kind in ("uniform", "grid") or fld.alpha == 0.0:     # no gradient direction: no Omega1
        denom = np.zeros(batch)
    else:
        denom = fld.alpha * gradient_cosine(theta_mid, fld.direction)
    amplitude = analysis.beat_amplitude(shapes) if shapes is not None else np.full(batch, np.nan)
    if nbeats - transient >= 2 and np.any(denom != 0.0):
        _warn_if_turned(theta_beats[:, transient], theta_beats[:, -1])

    noisy = scene.noise.rotational_diffusion > 0.0
    diffusion = rotational_diffusion(theta_beats[:, transient:], scene.run.samples_per_beat) if noisy else None
    out = []
    for i in range(batch):
        w = _finite_or_none(omega[i])
        row = {
            "omega_tau": w,
            "omega1_tau": (None if w is None or abs(denom[i]) < 1e-300 else float(omega[i] / denom[i])),
            "speed": _finite_or_none(speed[i]),
            "amplitude": _finite_or_none(amplitude[i]),
            "beats": int(scene.run.beats),
            "wall_s": float(wall_s),
        }
        if noisy:
            row["rotational_diffusion"] = _finite_or_none(diffusion[i])
        if series:
            row["theta_beats"] = theta_beats[i].tolist()
            row["com_beats"] = ends[i].tolist()
            row["theta_mid"] = float(theta_mid[i])
        out.append(row)
    return out


def rotational_diffusion(theta_beats: np.ndarray, samples_per_beat: int) -> np.ndarray:
    """D_r (1 / tau) of each swimmer from its beat-averaged angles (B, K): the variance of the
    increments between consecutive beat averages, about their mean (the deterministic turning, taken
    as constant over the window), over its value for rotational diffusion, 2 D_r tau (2 n^2 + 1) / (3 n^2)
    for averages of n samples (2/3 of the variance of point increments). Relative standard error:
    :func:`rotational_diffusion_error`; NaN for K < 3."""
    inc = np.diff(theta_beats, axis=-1)
    if inc.shape[-1] < 2:
        return np.full(theta_beats.shape[0], np.nan)
    n = samples_per_beat
    return inc.var(axis=-1, ddof=1) / (2.0 * (2.0 * n * n + 1.0) / (3.0 * n * n))


def rotational_diffusion_error(beats_fitted: int) -> float:
    """Relative standard error of :func:`rotational_diffusion` from ``beats_fitted`` beat averages
    (K - 1 increments about their mean: sqrt(2 / (K - 2)))."""
    return math.sqrt(2.0 / max(beats_fitted - 2, 1))


def _warn_if_turned(theta_first, theta_last) -> None:
    """FitWarning for the swimmers that turned by more than TURN_TOLERANCE between the first and
    the last beat of the fit (towards the gradient, after long runs): their rate was not constant,
    and Omega1 = Omega / (alpha cos theta_mid) is biased (by turn^2 / 24 and more)."""
    turn = np.abs(np.asarray(theta_last) - np.asarray(theta_first))
    bad = np.flatnonzero(~(turn <= TURN_TOLERANCE))
    if bad.size:
        i = int(bad[0])
        warnings.warn(f"Omega1 is not meaningful for {bad.size} of {turn.size} swimmers: swimmer {i} turned by "
                      f"{turn[i]:.2f} rad over the fit window (above {TURN_TOLERANCE:g} rad, where the bias of "
                      f"Omega1 reaches 1 %); use fewer run.beats or a smaller field.alpha", FitWarning, stacklevel=3)


def _finite_or_none(x) -> float | None:
    x = float(x)
    return x if math.isfinite(x) else None


# ------------------------------------------------------------- the pilot of integrator.tolerance
def _motion(scene: Scene, sigma: float, c0: float, steps: int) -> np.ndarray:
    """(Omega tau, Omega1 tau, v tau/L) of ``viscogym measure`` on the chain at Sp^4 = 10^sigma, C0 L =
    c0 and ``steps`` per beat, in the comoving gradient PILOT_ALPHA from theta = 0."""
    sc = calibration_scene(scene, sigma, steps, PILOT_BEATS, PILOT_TRANSIENT, PILOT_ALPHA)
    sc = sc.with_overrides({"flagellum.c0": c0, "initial.theta": 0.0})
    with warnings.catch_warnings():       # a coarse pilot step may need substeps or turn far: that is its error
        warnings.simplefilter("ignore")
        r = measure(sc)
    return np.array([r[k] if r[k] is not None else math.nan for k in ("omega_tau", "omega1_tau", "speed")])


@lru_cache(maxsize=64)
def _steps(flagellum_json: str, spb: int, sigmas: tuple, c0s: tuple, tolerance: float,
           order: int = 2) -> tuple[int, float]:
    scene = validate_scene({"flagellum": json.loads(flagellum_json), "run": {"samples_per_beat": spb},
                            "integrator": {"order": order}})
    motion = cache(lambda sigma, c0, steps: _motion(scene, sigma, c0, steps))
    return choose_steps(motion, ladder(spb), sigmas, c0s, tolerance, order)


def steps_for_tolerance(scene: Scene) -> tuple[int, float]:
    """(steps per beat, the pilot's error estimate at it) for ``scene``'s integrator.tolerance; a
    ToleranceWarning if even MAX_STEPS does not meet it."""
    tol = scene.integrator.tolerance
    flagellum = json.dumps({**scene.flagellum.model_dump(), "c0": 0.0}, sort_keys=True)
    steps, err = _steps(flagellum, scene.run.samples_per_beat, pilot_sigmas(scene), pilot_c0s(scene), tol,
                        scene.bdf_order)
    if not tolerance_met(err, tol):
        warnings.warn(f"integrator.tolerance = {tol:g}: not met at the most steps allowed ({steps} per beat; "
                      f"estimated error {err:.2g}); the run goes on at {steps} steps per beat", ToleranceWarning,
                      stacklevel=4)
    return steps, err
