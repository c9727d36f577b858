"""Accuracy asked as a tolerance: the steps per beat of the implicit integrator that keep a scene's
beat-averaged motion within ``integrator.tolerance`` (relative) of converged.

The integrator measures its own error on the scene's flagellum before the run (a pilot), at the
local sperm numbers the scene can reach (Sp^4 eta / eta0 over its field, :func:`sigma_range`) and
at C0 = 0 and the largest |C0| it can apply: ``viscogym measure`` of the chain in the paper's
comoving gradient (alpha = 0.4, theta = 0, 12 beats), with the scene's BDF order p. The error at n
steps per beat is 2^p / (2^p - 1) of the change from n to 2n (Richardson: 4/3 for BDF2, 8/7 for
BDF3), relative to Omega1 (C0 = 0) or Omega (C0 != 0), and to the speed. The step count is the smallest of a ladder of multiples of
run.samples_per_beat whose estimated error is below MARGIN x the tolerance at every pilot point,
confirmed by the pilot at that count (and raised while it is not). A scene that needs more than MAX_STEPS steps per beat runs
at MAX_STEPS with a ToleranceWarning. Pilots are kept per process (same scene, same answer).
Swimmers get the steps through :func:`viscogym.simulation.tolerance.steps_for_tolerance`, to
which the package hands :func:`steps_for_tolerance` of this module when it is imported.
"""
from __future__ import annotations

import json
import math
import warnings
from functools import cache, lru_cache

import numpy as np

from viscogym.analysis.calibration import calibration_scene
from viscogym.analysis.measure import measure, richardson
from viscogym.simulation.landscapes import scene_grid
from viscogym.simulation.scene import Scene, validate_scene
from viscogym.simulation.tolerance import MARGIN, ToleranceWarning, tolerance_met

LADDER = (32, 48, 64, 96, 128, 192, 256, 384, 512, 768, 1024, 1536, 2048, 3072, 4096)
MAX_STEPS = 4096
PILOT_ALPHA, PILOT_BEATS, PILOT_TRANSIENT = 0.4, 12, 2     # viscogym measure of the paper's scene
SIGMA_LIMITS = (0.0, 4.0)
"""log10 Sp^4_eff the pilot covers (the supported Sp^4 range 1 .. 1e4); beyond it, its edge."""


def sigma_range(scene: Scene) -> tuple[float, float]:
    """(lowest, highest) log10 Sp^4 eta / eta0 a run of ``scene`` can see at its swimmers' centres,
    clamped to SIGMA_LIMITS: the grid's range, the linear field from its floor to where a swimmer
    at scene.SWIM_SPEED_BOUND can reach in max(run.beats, env.max_beats) beats (Scene.reach), the
    exponential likewise."""
    f = scene.field
    base = math.log10(scene.flagellum.sp4)
    reach = scene.reach()
    lo = hi = 0.0                                  # ln eta / eta0
    if f.kind == "grid":
        grid = scene_grid(f)
        lo, hi = float(grid.min()), float(grid.max())
        if scene.env.random_landscape:             # other seeds: the generator's scale either way
            lo, hi = min(lo, -f.contrast), max(hi, f.contrast)
    elif f.kind == "linear":
        lo, hi = math.log(f.floor), math.log(max(f.floor, 1.0 + abs(f.alpha) * reach))
    elif f.kind == "exponential":
        lo, hi = -abs(f.alpha) * reach, abs(f.alpha) * reach
        if scene.env.min_eta is not None:        # the environments end an episode there
            lo = max(lo, math.log(scene.env.min_eta))
    clamp = lambda s: min(max(s, SIGMA_LIMITS[0]), SIGMA_LIMITS[1])   # noqa: E731
    return clamp(base + lo / math.log(10.0)), clamp(base + hi / math.log(10.0))


def pilot_sigmas(scene: Scene) -> tuple[float, ...]:
    lo, hi = sigma_range(scene)
    if hi - lo < 0.25:
        return (round(lo, 3),)
    return tuple(round(s, 3) for s in np.linspace(lo, hi, 2 + int((hi - lo) // 1.0)))


def pilot_c0s(scene: Scene) -> tuple[float, ...]:
    """C0 L of the pilot: 0 and the largest |C0| the scene applies (its own, or env.c0_max)."""
    c = min(1.0, max(abs(scene.flagellum.c0), scene.env.c0_max))
    return (0.0, c)


def _motion(scene: Scene, sigma: float, c0: float, steps: int) -> np.ndarray:
    """(Omega tau, Omega1 tau, v tau/L) of ``viscogym measure`` on the chain at Sp^4 = 10^sigma, C0 L =
    c0 and ``steps`` per beat, in the comoving gradient PILOT_ALPHA from theta = 0."""
    sc = calibration_scene(scene, sigma, steps, PILOT_BEATS, PILOT_TRANSIENT, PILOT_ALPHA)
    sc = sc.with_overrides({"flagellum.c0": c0, "initial.theta": 0.0})
    with warnings.catch_warnings():       # a coarse pilot step may need substeps or turn far: that is its error
        warnings.simplefilter("ignore")
        r = measure(sc)
    return np.array([r[k] if r[k] is not None else math.nan for k in ("omega_tau", "omega1_tau", "speed")])


def relative_error(coarse: np.ndarray, fine: np.ndarray, c0: float, order: int = 2) -> float:
    """The largest relative error of the coarse motion, richardson(order) x its change to the fine
    one: of Omega, of Omega1 (C0 = 0: Omega / (alpha cos theta) of a heading that turned differently
    is a quantity of its own) and of the speed."""
    err = richardson(order) * np.abs(coarse - fine)
    worst = max(err[0] / abs(fine[0]), err[2] / abs(fine[2]))
    return float(max(worst, err[1] / abs(fine[1])) if c0 == 0.0 else worst)


def pilot_error(motion, sigma: float, c0s, steps: int, order: int = 2) -> float:
    """The relative error of the beat-averaged motion at ``steps`` per beat, at one sigma;
    ``motion(sigma, c0, steps)`` is :func:`_motion` of the scene (memoised by :func:`_steps`: the
    runs at 2n of one rung are the runs at n of another)."""
    return max(relative_error(motion(sigma, c0, steps), motion(sigma, c0, 2 * steps), c0, order) for c0 in c0s)


def _ladder(spb: int) -> list[int]:
    return sorted({spb * math.ceil(n / spb) for n in LADDER if spb * math.ceil(n / spb) <= MAX_STEPS})


@lru_cache(maxsize=64)
def _steps(flagellum_json: str, spb: int, sigmas: tuple, c0s: tuple, tolerance: float,
           order: int = 2) -> tuple[int, float]:
    scene = validate_scene({"flagellum": json.loads(flagellum_json), "run": {"samples_per_beat": spb},
                            "integrator": {"order": order}})
    motion = cache(lambda sigma, c0, steps: _motion(scene, sigma, c0, steps))
    return choose_steps(motion, _ladder(spb), sigmas, c0s, tolerance, order)


def choose_steps(motion, ladder: list[int], sigmas, c0s, tolerance: float, order: int = 2) -> tuple[int, float]:
    """(steps per beat, the pilot's error estimate there): the smallest count of ``ladder`` whose
    estimate meets MARGIN x ``tolerance`` (errors falling with n), found from the count predicted by
    the estimate at the third rung (the error falls as n^-order), raised rung by rung while its
    estimate misses and lowered while the rung below meets it (the last rung if none does).
    ``motion(sigma, c0, steps)``: the beat-averaged motion (Omega, Omega1, v)."""
    target = MARGIN * tolerance                                   # what the pilot's estimate must meet
    first = ladder[min(2, len(ladder) - 1)]                       # 64 steps per beat (or its multiple)
    need = first
    for sigma in sigmas:                                          # predicted from the error at `first`
        e = pilot_error(motion, sigma, c0s, first, order)
        need = max(need, first * (e / target) ** (1.0 / order))
    k = next((i for i, n in enumerate(ladder) if n >= need), len(ladder) - 1)

    def error(i):
        return max(pilot_error(motion, sigma, c0s, ladder[i], order) for sigma in sigmas)

    worst = error(k)
    while worst > target and k < len(ladder) - 1:      # raised while the estimate misses ...
        k += 1
        worst = error(k)
    while k > 0 and worst <= target:                  # ... and lowered while the rung below meets it
        below = error(k - 1)
        if below > target:
            break
        k, worst = k - 1, below
    return ladder[k], worst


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
