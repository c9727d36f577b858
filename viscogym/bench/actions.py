"""``viscogym bench actions``: how far the implicit integrator's configurations put a swimmer from a
converged run, passive and under an agent's actions (C0 changed every beat).

The flagellum of Viscotaxis-v0 (N = 30) in a uniform field (in the env's gradient, 100 beats down
it would leave the range where its episodes end, env.min_eta); ``swimmers`` start at angles spread over a
turn, at the origin. Each configuration runs them ``beats`` beats with C0 L = 0 (passive) and with
a new C0 L = c0_max u, u uniform in [-1, 1], every beat (one seeded sequence, the same for every
configuration); the reference is BDF2 at REFERENCE_STEPS steps per beat. Printed per
configuration: the polarity after the first 3 beats against the reference's (the start from the
straight rod), and the centre's miss after ``beats`` beats as a percentage of the distance the
reference travelled (median and largest over the swimmers).
"""
from __future__ import annotations

import json

import numpy as np

from viscogym.simulation.chain import IMPLICIT_DEFAULT_STEPS
from viscogym.simulation.scene import load_scene
from viscogym.simulation.swimmers import Swimmers

REFERENCE_STEPS = 1536
CONFIGURATIONS = ((3, 64), (3, 96), (3, 128), (2, 128), (2, 256))
"""(BDF order, steps per beat) compared; the defaults are model.IMPLICIT_DEFAULT_STEPS."""
START_BEATS = 3


def _run(order: int, steps: int, actions: np.ndarray, swimmers: int, c0_max: float):
    """(polarity after START_BEATS beats (rad), start centres, end centres) of ``swimmers`` swimmers
    taking the C0 L = c0_max * actions[beat] (one row per beat)."""
    scene = load_scene("viscotaxis", {"integrator.order": order, "integrator.steps_per_beat": steps,
                                      "field.kind": "uniform"})
    sw = Swimmers(scene, batch=swimmers)
    sw.reset(np.linspace(0.0, 2.0 * np.pi, swimmers, endpoint=False), np.zeros((swimmers, 2)))
    start = sw.pos.mean(axis=1)
    turn = None
    for beat, a in enumerate(actions):
        sw.c0[:] = c0_max * a
        sw.advance(1, warn_substeps=False)
        if beat + 1 == START_BEATS:
            turn = sw.theta.copy()
    return turn, start, sw.pos.mean(axis=1)


def measure(swimmers: int = 8, beats: int = 100, seed: int = 3) -> list[dict]:
    """One row per configuration (:data:`CONFIGURATIONS`, then the reference's own)."""
    c0_max = load_scene("viscotaxis").env.c0_max
    plans = {"passive": np.zeros((beats, swimmers)),
             "actions": np.random.default_rng(seed).uniform(-1.0, 1.0, (beats, swimmers))}
    ref = {name: _run(2, REFERENCE_STEPS, plan, swimmers, c0_max) for name, plan in plans.items()}
    rows = []
    for order, steps in CONFIGURATIONS:
        row = {"order": order, "steps_per_beat": steps, "default": IMPLICIT_DEFAULT_STEPS[order] == steps}
        for name, plan in plans.items():
            turn, start, end = _run(order, steps, plan, swimmers, c0_max)
            r_turn, r_start, r_end = ref[name]
            miss = 100.0 * np.linalg.norm(end - r_end, axis=1) / np.linalg.norm(r_end - r_start, axis=1)
            row[f"{name}_miss_median_pct"] = float(np.median(miss))
            row[f"{name}_miss_max_pct"] = float(miss.max())
            if name == "passive":
                row["start_turn_error_deg"] = float(np.median(np.abs(np.degrees(turn - r_turn))))
        rows.append(row)
    return rows


def run(quick: bool = False, as_json: bool = False) -> int:
    swimmers, beats = (4, 20) if quick else (8, 100)
    rows = measure(swimmers, beats)
    if as_json:
        print(json.dumps({"swimmers": swimmers, "beats": beats, "reference_steps": REFERENCE_STEPS, "rows": rows}))
        return 0
    print(f"Viscotaxis-v0's flagellum (N = 30) in a uniform field, {swimmers} swimmers, {beats} beats, against BDF2 at "
          f"{REFERENCE_STEPS} steps per beat; miss: the centre's distance from the reference's, % of the "
          f"distance travelled")
    head = ("integrator", "start turn error deg", "passive miss % (median, max)", "actions miss % (median, max)")
    lines = [head]
    for r in rows:
        name = f"BDF{r['order']}, {r['steps_per_beat']} steps" + (" (default)" if r["default"] else "")
        lines.append((name, f"{r['start_turn_error_deg']:.3f}",
                      f"{r['passive_miss_median_pct']:.3f}, {r['passive_miss_max_pct']:.3f}",
                      f"{r['actions_miss_median_pct']:.3f}, {r['actions_miss_max_pct']:.3f}"))
    widths = [max(len(line[j]) for line in lines) for j in range(len(head))]
    for k, line in enumerate(lines):
        print("  ".join(cell.rjust(w) for cell, w in zip(line, widths)))
        if k == 0:
            print("  ".join("-" * w for w in widths))
    return 0
