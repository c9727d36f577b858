"""``viscogym bench spp``: what the orientation model costs per beat against the bead chain, in one run.

Both models step the same scene (Viscotaxis-v0's flagellum and field, a uniform field, a landscape)
on one core: the SPP with model.steps_per_beat midpoint steps and run.samples_per_beat samples per
beat (4 each, the fewest the scene allows), for batches of 1 to 16384 swimmers; the chain at its
default 128 steps for a batch of 64. Compile time is excluded from every figure and printed apart.

The goal of 1e6 SPP beats/s on one core was set where today's bead-chain kernel (the per-swimmer
code, one swimmer, N = 30, 128 steps per beat: ``viscogym bench``'s reference) ran
REFERENCE_BEATS_PER_S; this machine may be slower or faster, so the bench also times that kernel in
the same run and states the goal as the ratio GOAL_BEATS_PER_S / REFERENCE_BEATS_PER_S to it.
"""
from __future__ import annotations

import json

import numba
import numpy as np

from viscogym.bench.physics import beats_per_second, bench_scene, timed_rate
from viscogym.simulation import load_scene
from viscogym.simulation.orientation import make_swimmers
from viscogym.utils.tables import format_table

FIELDS = {"uniform": ("viscotaxis", {"field.kind": "uniform"}), "linear": ("viscotaxis", {}),
          "grid": ("viscotaxis-landscape", {})}
SPP_BATCHES = (1, 64, 1024, 16384)
CHAIN_BATCH = 64
GOAL_BEATS_PER_S = 1e6
REFERENCE_BEATS_PER_S = 1004.0   # today's kernel where the goal was set (one swimmer, N = 30, 128 steps)


def _swimmers(field: str, model: str, batch: int):
    name, over = FIELDS[field]
    over = {**over, "model.kind": model, "run.samples_per_beat": 4, "model.steps_per_beat": 4}
    sw = make_swimmers(load_scene(name, over), batch)
    sw.reset(np.linspace(-3.0, 3.0, batch), np.zeros((batch, 2)))
    return sw


def measure(quick: bool = False) -> dict:
    numba.set_num_threads(1)
    compile_s = {}
    rows = []
    reference, _ = beats_per_second(bench_scene(30, "implicit", 128), batch=1, kernel="per-swimmer")
    for field in FIELDS:
        chain = _swimmers(field, "bead-chain", CHAIN_BATCH)
        compile_s[f"chain, {field}"] = chain.warm_up()
        chain_rate, _ = timed_rate(chain)
        for batch in (SPP_BATCHES[:3] if quick else SPP_BATCHES):
            spp = _swimmers(field, "spp", batch)
            key = f"spp, {field}"
            if key not in compile_s:
                compile_s[key] = spp.warm_up()
            spp.warm_up()
            rate, _ = timed_rate(spp, max_chunk=None)     # fast beats: calls long enough to time
            rows.append({"field": field, "batch": batch, "spp_beats_per_s": rate, "ns_per_beat": 1e9 / rate,
                         "chain_beats_per_s": chain_rate, "ratio": rate / chain_rate,
                         "per_reference": rate / reference})
    return {"rows": rows, "compile_s": compile_s, "reference_beats_per_s": reference,
            "goal_per_reference": GOAL_BEATS_PER_S / REFERENCE_BEATS_PER_S}


def run(quick: bool = False, as_json: bool = False) -> int:
    result = measure(quick)
    if as_json:
        print(json.dumps(result))
        return 0
    print("first call (compile or cache load): " + ", ".join(f"{k} {v:.2f} s" for k, v in result["compile_s"].items()))
    print(format_table(result["rows"], [("field", "field", None), ("batch", "SPP batch", "d"),
                                        ("spp_beats_per_s", "SPP beats/s", ".3g"), ("ns_per_beat", "ns/beat", ".0f"),
                                        ("chain_beats_per_s", f"chain beats/s (batch {CHAIN_BATCH})", ".4g"),
                                        ("ratio", "SPP / chain", ".0f"),
                                        ("per_reference", "SPP / today's kernel", ".0f")],
                       title="Orientation model against the bead chain, one core (beats of all swimmers)"))
    goal = result["goal_per_reference"]
    met = [f"{r['field']} at batch {r['batch']}" for r in result["rows"] if r["per_reference"] >= goal]
    print(f"today's kernel (one swimmer, N = 30, 128 steps per beat) here: {result['reference_beats_per_s']:.4g} beats/s; "
          f"the goal of {GOAL_BEATS_PER_S:.0e} beats/s where it ran {REFERENCE_BEATS_PER_S:.0f} is {goal:.0f}x it: "
          + ("met in " + ", ".join(met) if met else "not met"))
    return 0
