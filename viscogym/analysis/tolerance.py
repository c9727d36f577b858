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
This module holds the choice (pure functions of the pilot's motion); the pilot that runs the
measurements is :func:`viscogym.analysis.measure.steps_for_tolerance`, which the swimmers of a
scene with a tolerance are given (``Swimmers(scene, steps_for_tolerance=...)``).
"""
from __future__ import annotations

import math

import numpy as np

from viscogym.simulation.landscapes import scene_grid
from viscogym.simulation.scene import Scene
from viscogym.simulation.tolerance import MARGIN, ToleranceWarning  # noqa: F401  (ToleranceWarning: for users)

LADDER = (32, 48, 64, 96, 128, 192, 256, 384, 512, 768, 1024, 1536, 2048, 3072, 4096)
MAX_STEPS = 4096
PILOT_ALPHA, PILOT_BEATS, PILOT_TRANSIENT = 0.4, 12, 2     # viscogym measure of the paper's scene
SIGMA_LIMITS = (0.0, 4.0)
"""log10 Sp^4_eff the pilot covers (the supported Sp^4 range 1 .. 1e4); beyond it, its edge."""


def richardson(order: int) -> float:
    """The error of an integrator of ``order`` p at n steps is richardson(p) x its difference from
    the run at 2n (e(n) = 2^p e(2n), so the difference is (2^p - 1) e(2n)): 4/3 for BDF2, 8/7 for
    BDF3."""
    return 2.0**order / (2.0**order - 1.0)


RICHARDSON = richardson(2)
"""The factor of the second-order integrators (BDF2, verlet, the orientation model's midpoint)."""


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


def relative_error(coarse: np.ndarray, fine: np.ndarray, c0: float, order: int = 2) -> float:
    """The largest relative error of the coarse motion, richardson(order) x its change to the fine
    one: of Omega, of Omega1 (C0 = 0: Omega / (alpha cos theta) of a heading that turned differently
    is a quantity of its own) and of the speed."""
    err = richardson(order) * np.abs(coarse - fine)
    worst = max(err[0] / abs(fine[0]), err[2] / abs(fine[2]))
    return float(max(worst, err[1] / abs(fine[1])) if c0 == 0.0 else worst)


def pilot_error(motion, sigma: float, c0s, steps: int, order: int = 2) -> float:
    """The relative error of the beat-averaged motion at ``steps`` per beat, at one sigma;
    ``motion(sigma, c0, steps)`` is the pilot's motion of the scene (memoised by
    :func:`viscogym.analysis.measure.steps_for_tolerance`: the runs at 2n of one rung are the runs
    at n of another)."""
    return max(relative_error(motion(sigma, c0, steps), motion(sigma, c0, 2 * steps), c0, order) for c0 in c0s)


def ladder(spb: int) -> list[int]:
    """The step counts the pilot tries: LADDER rounded up to multiples of ``spb``, at most MAX_STEPS."""
    return sorted({spb * math.ceil(n / spb) for n in LADDER if spb * math.ceil(n / spb) <= MAX_STEPS})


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
