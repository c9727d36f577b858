"""The trainer's stop rule: training ends when its learning curve has stopped rising.

A section of ``hyperparams/<algo>.yml`` may hold ``stop: {window: 0.1, tolerance: 0.01, min_rows: 10}``.
After every rollout row of the learning curve (``progress.csv``) at T timesteps the trainer compares
the mean training return of the rows in the last ``window`` of the timesteps, (1 - window) T < t <= T,
with the mean of the ``window`` before, (1 - 2 window) T < t <= (1 - window) T; the run stops when
they differ by at most ``tolerance`` of the earlier mean's magnitude and each window holds at least
``min_rows`` rows (so the comparison spans enough rollouts to see a trend under the noise of single
rollouts). ``n_timesteps`` stays the budget's upper limit. The rule reads only the curve, which is
part of a checkpoint's state, so a resumed run stops where the uninterrupted one does.
"""
from __future__ import annotations

import math

DEFAULTS = {"window": 0.1, "tolerance": 0.01, "min_rows": 10}
LIMITS = {"window": (0.01, 0.5), "tolerance": (0.0, 1.0), "min_rows": (1, 10_000)}


def stop_config(raw, where: str) -> dict | None:
    """The ``stop`` section with its defaults filled in, or None (no stop rule); SystemExit with one
    line naming ``where``, the key and its allowed range for anything else."""
    if raw is None or raw is False:
        return None
    if raw is True:
        raw = {}
    if not isinstance(raw, dict):
        raise SystemExit(f"{where} stop = {raw!r}: expected a mapping with keys {', '.join(DEFAULTS)}")
    unknown = sorted(set(raw) - set(DEFAULTS))
    if unknown:
        raise SystemExit(f"{where} stop.{unknown[0]}: unknown key; allowed: {', '.join(DEFAULTS)}")
    out = {**DEFAULTS, **raw}
    for key, (lo, hi) in LIMITS.items():
        value = out[key]
        integer = key == "min_rows"
        ok = (not isinstance(value, bool) and isinstance(value, (int, float)) and math.isfinite(value)
              and lo <= value <= hi and (not integer or value == int(value)))
        if not ok:
            kind = "a whole number" if integer else "a number"
            raise SystemExit(f"{where} stop.{key} = {value!r}: expected {kind} from {lo:g} to {hi:g}")
        out[key] = int(value) if integer else float(value)
    return out


def window_means(curve: list[dict], window: float) -> tuple[float, float, int, int] | None:
    """(earlier mean, last mean, rows in the earlier window, rows in the last) of the curve's
    ``mean_return`` over the two windows ending at its last row's timesteps; None for an empty curve."""
    if not curve:
        return None
    total = int(curve[-1]["timesteps"])
    last_from = (1.0 - window) * total
    earlier_from = (1.0 - 2.0 * window) * total
    last, earlier = [], []
    for row in curve:
        t = int(row["timesteps"])
        r = float(row["mean_return"])
        if t > last_from:
            last.append(r)
        elif t > earlier_from:
            earlier.append(r)
    if not last or not earlier:
        return None
    return sum(earlier) / len(earlier), sum(last) / len(last), len(earlier), len(last)


def plateaued(curve: list[dict], stop: dict | None) -> bool:
    """Whether the stop rule ``stop`` (:func:`stop_config`) holds for the learning curve ``curve``."""
    if not stop:
        return False
    means = window_means(curve, stop["window"])
    if means is None:
        return False
    earlier, last, n_earlier, n_last = means
    if min(n_earlier, n_last) < stop["min_rows"]:
        return False
    return abs(last - earlier) <= stop["tolerance"] * abs(earlier)
