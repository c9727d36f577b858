"""``viscogym bench spp``: what the orientation model costs per beat against the bead chain, in one run.

Both models step the same scene (Viscotaxis-v0's flagellum and field, a uniform field, a landscape)
on one core: the SPP with model.steps_per_beat midpoint steps and run.samples_per_beat samples per
beat (4 each, the fewest the scene allows), for batches of 1 to 16384 swimmers; the chain at its
default (BDF3 at 96 steps) for a batch of 64. Then the SPP through gym.make_vec at 4096 swimmers per
shipped id (:func:`env_throughput`). Compile time is excluded from every figure and printed apart.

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

FIELDS = {"uniform": ("viscotaxis", {"field.kind": "uniform"}),
          "linear": ("viscotaxis", {"field.kind": "linear", "field.floor": 0.05}),
          "grid": ("viscotaxis-landscape", {})}
"""The fields timed: uniform, a gradient field (the linear one: its floor keeps the long timing runs
in range, where the exponential field would take a swimmer beyond |ln eta| = 20), a landscape."""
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


ENV_IDS = ("Viscotaxis-v0", "ViscotaxisRandomGradient-v0", "ViscotaxisNoisy-v0", "ViscotaxisEgocentric-v0",
           "ViscotaxisPaper-v0", "ViscotaxisLandscape-v0")
ENV_BATCH, ENV_STEPS = 4096, 300


def env_throughput(env_ids=ENV_IDS, num: int = ENV_BATCH, steps: int = ENV_STEPS, seed: int = 0) -> list[dict]:
    """Beats per second of ``gym.make_vec(id, num_envs=num, model="spp")`` on every thread numba has,
    over ``steps`` steps of uniform random actions (20 arrays, cycled), with the episodes' ends and
    resets (and their warm-up beats) inside the timing, after 5 untimed steps (compilation)."""
    import time

    import gymnasium as gym

    from viscogym import registration  # noqa: F401

    rows = []
    actions = np.random.default_rng(seed).uniform(-1.0, 1.0, (20, num, 1)).astype(np.float32)
    for env_id in env_ids:
        env = gym.make_vec(env_id, num_envs=num, vectorization_mode="vector_entry_point", model="spp")
        env.reset(seed=seed)
        for k in range(5):
            env.step(actions[k])
        physics0 = env.unwrapped.engine.physics_seconds
        t0 = time.perf_counter()
        for k in range(steps):
            env.step(actions[k % 20])
        wall = time.perf_counter() - t0
        physics = env.unwrapped.engine.physics_seconds - physics0
        env.close()
        rows.append({"env_id": env_id, "num_envs": num, "beats_per_s": num * steps / wall,
                     "physics_pct": 100.0 * physics / wall})
    return rows


def run(quick: bool = False, as_json: bool = False) -> int:
    threads = numba.get_num_threads()
    result = measure(quick)
    numba.set_num_threads(threads)
    result["env"] = env_throughput(ENV_IDS[:1], 256, 20) if quick else env_throughput()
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
    print()
    print(format_table(result["env"], [("env_id", "id", None), ("num_envs", "num_envs", "d"),
                                       ("beats_per_s", "beats/s", ".3g"), ("physics_pct", "kernel % of the step", ".0f")],
                       title=f"Through gym.make_vec(id, num_envs, model=\"spp\"), {numba.get_num_threads()} threads, "
                             f"random actions, resets included (goal {GOAL_BEATS_PER_S:.0e} beats/s at 4096)"))
    return 0


ACCURACY_FIELDS = {
    "uniform": ("viscotaxis", {"field.kind": "uniform"}),
    "exponential along +y (Viscotaxis-v0; ViscotaxisNoisy-v0 without its noise)": ("viscotaxis", {}),
    "exponential, random direction (ViscotaxisRandomGradient-v0, ViscotaxisEgocentric-v0)":
        ("viscotaxis-random-gradient", {}),
    "comoving, N = 50 (ViscotaxisPaper-v0)": ("viscotaxis-paper", {}),
    "grid, a landscape per swimmer (ViscotaxisLandscape-v0)": ("viscotaxis-landscape", {}),
}
"""The fields of the shipped ids, as :func:`accuracy` runs them."""
ACCURACY_TOLERANCE = 0.02


def _seeded_paths(scene_name: str, over: dict, model: str, num: int, beats: int, seed: int):
    """Centres (beats, num, 2) and ln eta there of ``num`` seeded swimmers of ``model``: start angles
    uniform, gradient directions and landscapes drawn where the scene draws them, and each steering
    C0 L = 0.3 a sin(2 pi k / P + phi) with a, P (20 .. 100 beats) and phi drawn per swimmer."""
    import math

    rng = np.random.default_rng(seed)
    scene = load_scene(scene_name, {**over, "model.kind": model})
    sw = make_swimmers(scene, num)
    sw.reset(rng.uniform(-math.pi, math.pi, num), np.zeros((num, 2)))
    if scene.env.random_direction:
        sw.set_direction(np.arange(num), rng.uniform(-math.pi, math.pi, num))
    if scene.field.kind == "grid":
        sw.set_landscape(np.arange(num), rng.integers(0, 2**62, num))
    amp, period, phase = rng.uniform(0.0, 1.0, num), rng.uniform(20.0, 100.0, num), rng.uniform(0.0, 2 * math.pi, num)
    com, log_eta = np.empty((beats, num, 2)), np.empty((beats, num))
    for k in range(beats):
        sw.c0[:] = 0.3 * amp * np.sin(2 * math.pi * k / period + phase)
        com[k] = sw.advance(1, raise_on_divergence=False).com[:, -1]
        log_eta[k] = sw.log_viscosity(com[k])
    return com, log_eta, scene


def accuracy(num: int = 256, beats: int = 200, seed: int = 0) -> list[dict]:
    """The orientation model against the bead chain (the env's default integrator) in every field of
    :data:`ACCURACY_FIELDS`: ``num`` seeded swimmers each (:func:`_seeded_paths`, the same draws for
    both models), the miss of the SPP's centre from the chain's after ``beats`` beats, or at the
    beat the chain reaches the scene's bottom (env.min_eta, where an episode ends), as a fraction
    of the distance the chain travelled until then."""
    import math

    rows = []
    for label, (name, over) in ACCURACY_FIELDS.items():
        chain, log_eta, scene = _seeded_paths(name, over, "bead-chain", num, beats, seed)
        spp, _, _ = _seeded_paths(name, over, "spp", num, beats, seed)
        end = np.full(num, beats - 1)
        if scene.env.min_eta is not None:
            hit = log_eta <= math.log(scene.env.min_eta)
            end = np.where(hit.any(axis=0), hit.argmax(axis=0), beats - 1)
        step = np.linalg.norm(np.diff(np.concatenate([np.zeros((1, num, 2)), chain]), axis=0), axis=-1)
        travelled = np.array([step[:end[i] + 1, i].sum() for i in range(num)])
        miss = np.linalg.norm(spp[end, np.arange(num)] - chain[end, np.arange(num)], axis=-1) / travelled
        rows.append({"field": label, "swimmers": num, "median": float(np.median(miss)),
                     "p95": float(np.percentile(miss, 95)), "max": float(miss.max()),
                     "within": int((miss <= ACCURACY_TOLERANCE).sum()), "bottom": int((end < beats - 1).sum())})
    return rows


def run_accuracy(num: int = 256, as_json: bool = False) -> int:
    """Print :func:`accuracy` (or JSON); exit status 1 if any swimmer misses by more than 2 %."""
    import os

    rows = accuracy(num)
    if as_json:
        print(json.dumps(rows))
    else:
        load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
        for r in rows:
            r.update(median_pct=100 * r["median"], p95_pct=100 * r["p95"], max_pct=100 * r["max"])
        print(format_table(rows, [("field", "field", None), ("median_pct", "median miss %", ".2f"),
                                  ("p95_pct", "95th percentile %", ".2f"), ("max_pct", "largest %", ".2f"),
                                  ("within", f"within {ACCURACY_TOLERANCE:.0%}", None),
                                  ("bottom", "reached the bottom", None)],
                           f"Orientation model against the bead chain: {num} seeded swimmers per field, 200 beats, "
                           f"miss of the centre / distance travelled (load average {load:.2f} at the end)"))
    return 0 if all(r["within"] == r["swimmers"] for r in rows) else 1

