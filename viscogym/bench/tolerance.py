"""``viscogym bench tolerance``: the trade restated as tolerance -> steps per beat -> achieved error
-> beats per second, across the supported range, measured in one run.

At each point (N = 30, the paper's comoving gradient; Sp^4 from 1 to 1e4 and the largest
amplitude) and each tolerance, the integrator picks its steps per beat from its pilot; the
achieved error is that of ``viscogym measure`` against the same scene at REFERENCE_STEPS steps per
beat (the larger of the Omega1, Omega and speed errors), and beats/s is one swimmer on one core at
the steps chosen (compile time excluded). ``--plot`` draws error against beats/s.
"""
from __future__ import annotations

import json
import time
import warnings

import numba

from viscogym.analysis.measure import FitWarning, measure, steps_for_tolerance
from viscogym.bench.physics import timed_rate
from viscogym.simulation import load_scene
from viscogym.simulation.swimmers import Swimmers
from viscogym.utils import files
from viscogym.utils.tables import format_table

SCENE = "viscotaxis-paper"
POINTS = {"Sp^4 = 1": {"flagellum.sp4": 1.0}, "Sp^4 = 100": {}, "Sp^4 = 1e4": {"flagellum.sp4": 1e4},
          "Ac L = 12.6": {"flagellum.amplitude": 12.6}}
TOLERANCES = (0.03, 0.01, 0.003)
REFERENCE_STEPS = 2048
BASE = {"flagellum.beads": 30}


def _error(result: dict, ref: dict) -> float:
    keys = ("omega_tau", "omega1_tau", "speed")
    return max(abs(result[k] - ref[k]) / abs(ref[k]) for k in keys if result[k] is not None and ref[k])


def measure_trade(points=POINTS, tolerances=TOLERANCES) -> list[dict]:
    numba.set_num_threads(1)
    rows = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FitWarning)
        for name, over in points.items():
            ref = measure(load_scene(SCENE, {**BASE, **over, "integrator.steps_per_beat": REFERENCE_STEPS}))
            for tol in tolerances:
                scene = load_scene(SCENE, {**BASE, **over, "integrator.tolerance": tol})
                t0 = time.perf_counter()
                sw = Swimmers(scene, steps_for_tolerance=steps_for_tolerance)
                pilot_s = time.perf_counter() - t0
                sw.warm_up()
                rows.append({"point": name, "tolerance": tol, "steps": sw.steps_per_beat,
                             "estimate": sw.tolerance_error, "error": _error(measure(scene), ref),
                             "beats_per_s": timed_rate(sw, seconds=0.5)[0], "pilot_s": pilot_s})
    return rows


def plot(rows: list[dict], path: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    for name in dict.fromkeys(r["point"] for r in rows):
        sel = [r for r in rows if r["point"] == name]
        ax.loglog([r["beats_per_s"] for r in sel], [r["error"] for r in sel], "o-", label=name)
    for tol in TOLERANCES:
        ax.axhline(tol, color="0.8", lw=0.8, ls="--")
    ax.set_xlabel("beats / s (one swimmer, one core)")
    ax.set_ylabel("achieved error (against 2048 steps per beat)")
    ax.set_title("integrator.tolerance 0.03, 0.01, 0.003 (dashed)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    files.save_figure(fig, path, dpi=120)
    plt.close(fig)


def run(quick: bool = False, as_json: bool = False, plot_path: str | None = None) -> int:
    points = {k: POINTS[k] for k in ("Sp^4 = 100", "Sp^4 = 1e4")} if quick else POINTS
    rows = measure_trade(points, (0.01,) if quick else TOLERANCES)
    if as_json:
        print(json.dumps(rows))
    else:
        print(format_table(rows, [("point", "point", None), ("tolerance", "tolerance", "g"), ("steps", "steps/beat", "d"),
                                  ("estimate", "pilot's estimate", ".2%"), ("error", "achieved error", ".2%"),
                                  ("beats_per_s", "beats/s", ".0f"), ("pilot_s", "pilot s", ".1f")],
                           title=f"integrator.tolerance, N = {BASE['flagellum.beads']}, {SCENE} (error against "
                                 f"{REFERENCE_STEPS} steps per beat)"))
    if plot_path:
        plot(rows, plot_path)
    return 0
