"""``viscogym bench``: the integrators' speed-accuracy trade, measured in one run.

Prints, for N in {20, 30, 50} and a sweep of steps per beat of each integrator (implicit BDF2 and
BDF3, verlet): Omega1 tau, its error against the
converged value at that N, the speed error, beats per second on one core (compile time excluded
and reported separately), and the observed order of convergence in dt. Then the discretisation
error against N with the extrapolated N -> infinity value, the batch throughput on 1 and 2
threads, the cost of each field kind against the linear one, and the headline ratio implicit (<= 1 % Omega1 error) / verlet (converged) in beats/s.

Reference ("converged") value at each N: the implicit integrator at REFERENCE_STEPS steps per
beat; its change from half that many steps is printed beside it. Both integrators are compared
with the same overdamped reference; the verlet's remaining difference is its finite bead mass.
"""
from __future__ import annotations

import json
import math
import time
import warnings

import numba
import numpy as np

from viscogym.analysis.measure import measure_angles
from viscogym.physics.implicit import bdf_coefficient
from viscogym.physics import profile as pieces
from viscogym.simulation import SubdividedStepWarning, Swimmers, load_scene
from viscogym.simulation.chain import IMPLICIT_DEFAULT_STEPS, verlet_dt_bound
from viscogym.utils.tables import format_table

SCENE = "paper-symmetric"
BEATS, TRANSIENT = 10, 2
REFERENCE_STEPS = 1536
IMPLICIT_STEPS = {2: (32, 64, 96, 128, 192, 256, 384), 3: (64, 96, 128, 192)}
"""Steps per beat of the sweep for each BDF order (multiples of run.samples_per_beat)."""
VERLET_FACTORS = (1, 2)           # multiples of the verlet stability minimum
SWEEP_N = (20, 30, 50)
CONVERGENCE_N = (20, 30, 50, 80)
BATCHES = (1, 16, 64)
ACCURACY = 0.01                   # the headline's Omega1 error budget


def bench_scene(n: int, kind: str, steps: int | None, order: int = 2, **extra):
    over = {"flagellum.beads": n, "integrator.kind": kind, "integrator.steps_per_beat": steps,
            "integrator.order": order, "run.beats": BEATS, "run.transient": TRANSIENT, **extra}
    return load_scene(SCENE, over)


TIMING_SECONDS = 0.3              # each throughput figure is timed over at least this long


def beats_per_second(scene, batch: int = 1, kernel: str = "batched") -> tuple[float, float]:
    """Beats per second (all swimmers together) of a warmed-up batch, timed over >= TIMING_SECONDS,
    and the fraction of steps the implicit integrator had to subdivide (``kernel``: Swimmers')."""
    sw = Swimmers(scene, batch=batch, kernel=kernel)
    sw.warm_up()
    substeps = int(sw.substeps.sum())
    rate, beats = timed_rate(sw)
    return rate, float(sw.substeps.sum() - substeps) / (beats * batch * sw.steps_per_beat)


def timed_rate(sw, seconds: float = TIMING_SECONDS, max_chunk: int | None = 64) -> tuple[float, int]:
    """(beats per second of all swimmers together, beats timed) of a warmed-up batch of any model,
    advanced in calls of 1, 2, 4, ... beats (at most ``max_chunk``) for at least ``seconds``."""
    beats, wall, chunk = 0, 0.0, 1
    while wall < seconds:
        t0 = time.perf_counter()
        sw.advance(chunk, warn_substeps=False)
        wall += time.perf_counter() - t0
        beats += chunk
        chunk = 2 * chunk if max_chunk is None else min(2 * chunk, max_chunk)
    return beats * sw.batch / wall, beats


def method(kind: str, order: int = 2) -> str:
    """The sweep's name of an integrator: "implicit BDF2", "implicit BDF3" or "verlet"."""
    return f"implicit BDF{order}" if kind == "implicit" else kind


def _run(n: int, kind: str, steps: int | None, timed: bool = True, order: int = 2) -> dict:
    scene = bench_scene(n, kind, steps, order)
    with warnings.catch_warnings():   # subdivided steps are counted in the table instead
        warnings.simplefilter("ignore", SubdividedStepWarning)
        row = measure_angles(scene, [scene.initial.theta])[0]
    rate, subdivided = beats_per_second(scene) if timed else (None, None)
    return {"N": n, "integrator": method(kind, order), "steps_per_beat": Swimmers(scene).steps_per_beat,
            "omega1_tau": row["omega1_tau"], "speed": row["speed"], "beats_per_s": rate,
            "subdivided": subdivided if kind == "implicit" else None}


def compile_times() -> dict:
    """First-call seconds of each kernel in this process (numba compile, or cache load if warm):
    the implicit integrator's per-swimmer kernel, its batched kernel (serial and parallel), verlet."""
    out = {}
    for name, kind, batch, kernel in (("implicit", "implicit", 1, "per-swimmer"),
                                      ("implicit parallel", "implicit", 2, "per-swimmer"),
                                      ("batched", "implicit", 1, "batched"),
                                      ("batched parallel", "implicit", 2, "batched"),
                                      ("verlet", "verlet", 1, "batched")):
        sw = Swimmers(bench_scene(10, kind, None), batch=batch, kernel=kernel)
        t0 = time.perf_counter()
        sw.warm_up()
        out[name] = time.perf_counter() - t0
    return out


def verlet_minimum_steps(n: int) -> int:
    return math.ceil(1.0 / verlet_dt_bound(Swimmers(bench_scene(n, "verlet", None)).chain))


def sweep(ns=SWEEP_N, implicit_steps=IMPLICIT_STEPS, verlet_factors=VERLET_FACTORS, progress=print):
    """Rows of the speed-accuracy table and the reference value at each N."""
    rows, refs = [], {}
    for n in ns:
        ref = _run(n, "implicit", REFERENCE_STEPS, timed=False)
        half = _run(n, "implicit", REFERENCE_STEPS // 2, timed=False)
        refs[n] = {"omega1_tau": ref["omega1_tau"], "speed": ref["speed"],
                   "change_from_half_steps": ref["omega1_tau"] / half["omega1_tau"] - 1.0}
        runs = [_run(n, "implicit", s, order=order) for order, steps in implicit_steps.items() for s in steps]
        vmin = verlet_minimum_steps(n)
        runs += [_run(n, "verlet", f * vmin, timed=(n < 50 or f == 1)) for f in verlet_factors]
        for r in runs:
            r["omega1_err"] = r["omega1_tau"] / ref["omega1_tau"] - 1.0
            r["speed_err"] = r["speed"] / ref["speed"] - 1.0
            if r["beats_per_s"]:
                r["s_per_beat"] = 1.0 / r["beats_per_s"]
                r["bead_steps_per_s"] = r["beats_per_s"] * r["steps_per_beat"] * n
        for order in implicit_steps:
            _observed_order([r for r in runs if r["integrator"] == method("implicit", order)])
        rows += runs
        progress(f"  N = {n}: done")
    return rows, refs


def _observed_order(imp: list[dict]) -> None:
    """Each row's observed order in dt to the next row of the same method (None where undefined)."""
    for coarse, fine in zip(imp, imp[1:]):
        ratio = coarse["omega1_err"] / fine["omega1_err"] if fine["omega1_err"] else math.nan
        dt_ratio = fine["steps_per_beat"] / coarse["steps_per_beat"]
        coarse["order"] = math.log(abs(ratio)) / math.log(dt_ratio) if ratio > 0 else None


def n_convergence(ns=CONVERGENCE_N) -> dict:
    """Converged Omega1 at each N and a Richardson extrapolation Omega1(h) = Omega_inf + C h^p, h = b."""
    vals = {n: _run(n, "implicit", REFERENCE_STEPS, timed=False)["omega1_tau"] for n in ns}
    (n1, w1), (n2, w2), (n3, w3) = list(vals.items())[-3:]
    h1, h2, h3 = (1.0 / (n - 1) for n in (n1, n2, n3))
    # solve w = W + C h^p through the three finest points (p by bisection on the ratio equation)
    target = (w1 - w2) / (w2 - w3)
    lo, hi = 0.1, 6.0
    for _ in range(100):
        p = 0.5 * (lo + hi)
        val = (h1**p - h2**p) / (h2**p - h3**p)
        lo, hi = (p, hi) if val < target else (lo, p)
    c = (w2 - w3) / (h2**p - h3**p)
    w_inf = w3 - c * h3**p
    rows = [{"N": n, "omega1_tau": w, "rel_to_inf": w / w_inf - 1.0} for n, w in vals.items()]
    return {"rows": rows, "omega1_inf": w_inf, "order_in_b": p}


def batch_throughput(n: int = 30, steps: int | None = None, batches=BATCHES) -> list[dict]:
    """Beats per second of B swimmers stepped in one call, on 1 and 2 threads."""
    rows = []
    for threads in sorted({1, min(2, numba.config.NUMBA_NUM_THREADS)}):
        numba.set_num_threads(threads)
        for b in batches:
            rate, _ = beats_per_second(bench_scene(n, "implicit", steps), batch=b)
            rows.append({"threads": threads, "B": b, "beats_per_s": rate, "per_core": rate / threads})
    numba.set_num_threads(1)
    base = {r["B"]: r["beats_per_s"] for r in rows if r["threads"] == 1}
    for r in rows:
        r["scaling"] = r["beats_per_s"] / base[r["B"]]
    return rows


KERNEL_BATCHES = (1, 8, 16, 64, 256)
BDF3_FEWEST_STEPS = 64
"""The fewest steps per beat (a multiple of run.samples_per_beat = 32) at which BDF3 keeps Omega1
within 1 % of converged at N = 30 at a constant C0 (the sweep prints its error; 32 steps are 6 %
off); at 64 Newton's work per step grows with N. Its default is 96 (model.IMPLICIT_DEFAULT_STEPS)."""
KERNEL_NS = (10, 20, 30, 50, 100, 200)


KERNEL_ROUNDS = 5
"""Rounds of the kernel comparison: the configurations of a row are timed in turn, each round, and
a ratio is the median over the rounds of that round's ratio (a change of machine load between
rounds hits both sides of a ratio alike)."""


def _kernel_swimmers(n: int, batch: int, fewest: bool = True) -> dict:
    """Warmed-up ``batch`` swimmers of N = n in each configuration of the kernel comparison:
    today's per-swimmer kernel ("old", BDF2), the batched one ("new", BDF2) and the batched BDF3
    ("bdf3"), each at its order's default steps per beat, and, if ``fewest``, the batched BDF3 at
    BDF3_FEWEST_STEPS ("bdf3_fewest")."""
    configs = {"old": (bench_scene(n, "implicit", None), "per-swimmer"),
               "new": (bench_scene(n, "implicit", None), "batched"),
               "bdf3": (bench_scene(n, "implicit", None, order=3), "batched")}
    if fewest:
        configs["bdf3_fewest"] = (bench_scene(n, "implicit", BDF3_FEWEST_STEPS, order=3), "batched")
    swimmers = {}
    for name, (scene, kernel) in configs.items():
        swimmers[name] = Swimmers(scene, batch=batch, kernel=kernel)
        swimmers[name].warm_up()
    return swimmers


def _kernel_pair(n: int, batch: int, threads: int = 1, rounds: int = KERNEL_ROUNDS) -> dict:
    """Beats per second of ``batch`` swimmers on ``threads`` threads: today's per-swimmer kernel
    (BDF2), the batched one (BDF2, the same results) and the batched one with BDF3, each at its
    order's default steps per beat, and BDF3 at BDF3_FEWEST_STEPS, timed in turn for ``rounds``
    rounds of at least TIMING_SECONDS / rounds each; BDF3's Newton iterations per step and its
    cost per bead and Newton iteration."""
    numba.set_num_threads(threads)
    try:
        swimmers = _kernel_swimmers(n, batch)
        rates = {name: [] for name in swimmers}
        iters = steps = 0
        for _ in range(rounds):
            for name, sw in swimmers.items():
                before = int(sw.newton_iters.sum())
                rate, beats = timed_rate(sw, TIMING_SECONDS / rounds)
                rates[name].append(rate)
                if name == "bdf3":
                    iters += int(sw.newton_iters.sum()) - before
                    steps += beats * batch * sw.steps_per_beat
    finally:
        numba.set_num_threads(1)
    rates = {name: np.array(r) for name, r in rates.items()}
    row = {"N": n, "B": batch, "threads": threads}
    for name, r in rates.items():
        row[name] = float(np.median(r))
        if name != "old":
            row[("ratio" if name == "new" else name + "_ratio")] = float(np.median(r / rates["old"]))
    newton = iters / steps
    bdf3_steps = swimmers["bdf3"].steps_per_beat
    return {**row, "old_us_per_swimmer_beat": 1e6 / row["old"], "new_us_per_swimmer_beat": 1e6 / row["new"],
            "new_us_per_bead_beat": 1e6 / (row["new"] * n), "bdf3_us_per_swimmer_beat": 1e6 / row["bdf3"],
            "bdf3_us_per_bead_beat": 1e6 / (row["bdf3"] * n), "bdf3_newton_per_step": newton,
            "bdf3_us_per_bead_iteration": 1e6 / (row["bdf3"] * n * newton * bdf3_steps)}


def thread_scaling(n: int, batch: int, threads: int, rounds: int = KERNEL_ROUNDS) -> dict:
    """Beats per second on ``threads`` threads over one thread of today's kernel, the batched BDF2
    and the batched BDF3 (each order's default steps): in every round each is timed on one thread,
    then on ``threads``; the median of the rounds' ratios (the same parallel kernel both times)."""
    swimmers = _kernel_swimmers(n, batch, fewest=False)
    ratios = {name: [] for name in swimmers}
    try:
        for _ in range(rounds):
            for name, sw in swimmers.items():
                rate = {}
                for t in (1, threads):
                    numba.set_num_threads(t)
                    rate[t], _ = timed_rate(sw, TIMING_SECONDS / rounds)
                ratios[name].append(rate[threads] / rate[1])
    finally:
        numba.set_num_threads(1)
    return {f"{name}_vs_1_thread": float(np.median(r)) for name, r in ratios.items()}


def bead_scaling(ns=KERNEL_NS, batch: int = 64, rounds: int = KERNEL_ROUNDS) -> dict:
    """The batched BDF3's cost (its default steps, ``batch`` swimmers, one thread) at each N of
    ``ns`` relative to N = 30, per bead-beat and per bead and Newton iteration: every round times
    each N in turn; the median over the rounds of each round's ratio (linear cost in N: 1.0 at
    every N). {N: {"per_bead_beat": ratio, "per_bead_iteration": ratio}}."""
    swimmers = {n: Swimmers(bench_scene(n, "implicit", None, order=3), batch=batch) for n in ns}
    for sw in swimmers.values():
        sw.warm_up()
    per_bead = {n: [] for n in ns}
    per_iteration = {n: [] for n in ns}
    for _ in range(rounds):
        for n, sw in swimmers.items():
            before = int(sw.newton_iters.sum())
            rate, beats = timed_rate(sw, TIMING_SECONDS / rounds)
            iterations_per_beat = (int(sw.newton_iters.sum()) - before) / (beats * batch)
            per_bead[n].append(1.0 / (rate * n))
            per_iteration[n].append(1.0 / (rate * n * iterations_per_beat))

    def vs_30(cost, n):
        return float(np.median(np.array(cost[n]) / np.array(cost[30])))
    return {n: {"per_bead_beat": vs_30(per_bead, n), "per_bead_iteration": vs_30(per_iteration, n)} for n in ns}


def _same_bits(n: int = 30, batch: int = 11, beats: int = 10, order: int = 2) -> bool:
    """Whether both kernels give the same positions, velocities, samples and counters bit for bit
    over ``beats`` beats of ``batch`` swimmers with different C0 (a ragged batch of lanes)."""
    runs = []
    for kernel in ("per-swimmer", "batched"):
        sw = Swimmers(bench_scene(n, "implicit", None, order), batch=batch, kernel=kernel)
        sw.c0[:] = np.linspace(-1.0, 1.0, batch)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", SubdividedStepWarning)
            smp = sw.advance(beats)
        runs.append([sw.pos, sw.vel, sw.vel_prev, sw.vel_prev2, sw.vel_prev3, sw.t, sw.newton_iters, sw.substeps,
                     smp.theta, smp.com])
    return all(np.array_equal(a, b) for a, b in zip(*runs))


def kernel_comparison(quick: bool = False) -> dict:
    """The batched kernel against today's per-swimmer kernel, as ratios measured side by side: a
    single swimmer, 64 swimmers on one core, the batch sweep (cost per swimmer), the N sweep (cost
    per bead) and 1 against 2 threads; and whether the two agree bit for bit."""
    batches = (1, 64) if quick else KERNEL_BATCHES
    ns = (10, 30) if quick else KERNEL_NS
    rows = [dict(_kernel_pair(30, b), case=f"batch {b}, 1 thread") for b in batches]
    rows += [dict(_kernel_pair(n, 64), case=f"N = {n}, batch 64, 1 thread") for n in ns if n != 30]
    in_n = bead_scaling(tuple(sorted(set(ns) | {30})))
    for r in rows:
        if r["B"] == 64 and r["threads"] == 1:
            r["bdf3_per_bead_vs_30"] = in_n[r["N"]]["per_bead_beat"]
            r["bdf3_per_iteration_vs_30"] = in_n[r["N"]]["per_bead_iteration"]
    two = min(2, numba.config.NUMBA_NUM_THREADS)
    if two > 1:
        rows.append(dict(_kernel_pair(30, 64, two), **thread_scaling(30, 64, two), case=f"batch 64, {two} threads"))
    beats = 2 if quick else 10
    return {"rows": rows, "identical": _same_bits(beats=beats) and _same_bits(beats=beats, order=3),
            "bead_exponent": bead_exponent(in_n)}


def bead_exponent(in_n: dict) -> dict:
    """The exponents p of BDF3's cost per swimmer-beat ~ N^p and of its cost per swimmer and
    Newton iteration ~ N^p, least squares in log-log over the N of :func:`bead_scaling`'s
    output ``in_n`` (1.0: linear in N)."""
    order = sorted(in_n)
    ns = np.array(order, dtype=float)

    def slope(key):
        cost = ns * np.array([in_n[n][key] for n in order])   # cost per swimmer, in N = 30's per bead
        return float(np.polyfit(np.log(ns), np.log(cost), 1)[0])
    return {"per_beat": slope("per_bead_beat"), "per_iteration": slope("per_bead_iteration"),
            "N": (int(ns[0]), int(ns[-1]))}


FIELD_SCENES = {
    "uniform": {"field.kind": "uniform"},
    "linear": {"field.kind": "linear", "field.alpha": 0.4},
    "linear, rotating": {"field.kind": "linear", "field.alpha": 0.4, "field.rotation_rate": 0.05},
    "grid holding the linear field": {"field.kind": "grid"},
    "grid (patches)": {"field.kind": "grid", "field.generator": "patches"},
}
"""The fields whose cost per beat :func:`field_costs` compares (against the linear one). The grid
that holds the linear field (ln(1 + 0.4 y) at its nodes) moves the swimmer along the same path as
the linear field itself, so its extra cost is the interpolation's alone; in the patches the
swimmer meets other viscosities, which change the Newton work."""


def _field_swimmer(n: int, name: str, batch: int = 1, kernel: str = "batched") -> Swimmers:
    sw = Swimmers(bench_scene(n, "implicit", None, **FIELD_SCENES[name]), batch=batch, kernel=kernel)
    if name == "grid holding the linear field":
        f = sw.field
        ny, nx = f.grids.shape[1:]
        y = f.params[0]["y0"] + f.params[0]["h"] * np.arange(ny)
        f.grids[0] = np.log(np.maximum(0.05, 1.0 + 0.4 * y))[:, None] * np.ones(nx)
    sw.warm_up()
    return sw


FIELD_BATCHES = (1, 64)
"""The batches of the field-cost table: one swimmer (the per-swimmer code) and the training runs'
64 (the batched kernel's SIMD lanes, where a grid field is interpolated lane by lane)."""


def field_costs(n: int = 30, rounds: int = 5, beats: int = 20, batch: int = 1) -> list[dict]:
    """Beats per second (all ``batch`` swimmers together) in each field of FIELD_SCENES, the kinds
    timed in turn for ``rounds`` rounds of ``beats`` beats; the cost per beat relative to the
    linear field is the median over the rounds of each round's time ratio (a change of machine
    load between rounds hits both sides of a ratio alike), the rate the median of the rounds."""
    swimmers = {name: _field_swimmer(n, name, batch) for name in FIELD_SCENES}
    times = {name: [] for name in swimmers}
    for _ in range(rounds):
        for name, sw in swimmers.items():
            t0 = time.perf_counter()
            sw.advance(beats, warn_substeps=False)
            times[name].append(time.perf_counter() - t0)
    times = {name: np.array(t) for name, t in times.items()}
    return [{"field": name, "B": batch, "beats_per_s": beats * batch / float(np.median(times[name])),
             "cost_vs_linear": float(np.median(times[name] / times["linear"])) - 1.0,
             "newton_per_step": float(sw.newton_iters.sum()) / (float(sw.t.sum()) * sw.steps_per_beat)}
            for name, sw in swimmers.items()]


def profile(n: int = 30, steps: int | None = None, order: int = 2) -> dict:
    """Where a beat of the implicit integrator goes: microseconds per call of each piece of a
    Newton iteration, the iterations and refactorisations per step, and the measured beat."""
    scene = bench_scene(n, "implicit", steps, order)
    sw = Swimmers(scene)
    sw.warm_up()
    sw.advance(2, warn_substeps=False)
    pos = sw.pos[0].copy()
    rot, xi = pieces.newton_inputs(sw.chain, pos, 0.3, 0.0)
    c = bdf_coefficient(order, sw.dt)
    reps = 20000
    timings = {}
    for name, fn in pieces.PIECES:
        fn(sw.chain, pos, rot, xi, c, 10)
        t0 = time.perf_counter()
        fn(sw.chain, pos, rot, xi, c, reps)
        timings[name] = (time.perf_counter() - t0) / reps * 1e6
    iters0 = int(sw.newton_iters[0])
    t0 = time.perf_counter()
    sw.advance(20, warn_substeps=False)
    beat_us = (time.perf_counter() - t0) / 20 * 1e6
    iters = (int(sw.newton_iters[0]) - iters0) / (20 * sw.steps_per_beat)
    full = timings["forces"] + timings["assembly+factor"] + timings["triangular solves"]
    return {"N": n, "order": order, "steps_per_beat": sw.steps_per_beat, "newton_per_step": iters,
            "us_per_call": timings, "us_per_full_newton_iteration": full,
            "us_per_beat_measured": beat_us, "beats_per_s": 1e6 / beat_us,
            "us_per_beat_if_all_full_newton": full * iters * sw.steps_per_beat}


def headline(rows: list[dict], ns=(30, 50)) -> list[dict]:
    out = []
    for n in ns:
        imp = [r for r in rows if r["N"] == n and r["integrator"].startswith("implicit")
               and abs(r["omega1_err"]) <= ACCURACY]
        ver = [r for r in rows if r["N"] == n and r["integrator"] == "verlet" and r["beats_per_s"]]
        if not imp or not ver:
            continue
        best = max(imp, key=lambda r: r["beats_per_s"])
        conv = min(ver, key=lambda r: r["steps_per_beat"])   # verlet at its stability minimum, already converged in dt
        out.append({"N": n, "implicit": best["integrator"], "implicit_steps": best["steps_per_beat"],
                    "implicit_err": best["omega1_err"],
                    "implicit_beats_per_s": best["beats_per_s"], "verlet_steps": conv["steps_per_beat"],
                    "verlet_beats_per_s": conv["beats_per_s"],
                    "ratio": best["beats_per_s"] / conv["beats_per_s"]})
    return out


def run(quick: bool = False, as_json: bool = False) -> int:
    """Print the tables (or one JSON object); ``quick``: N = 20 and 30 only, fewer steps (a smoke run)."""
    quiet = (lambda *a, **k: None) if as_json else print
    numba.set_num_threads(1)
    comp = compile_times()
    quiet("kernel first call (compile or cache load): " + ", ".join(f"{k} {v:.2f} s" for k, v in comp.items())
          + " -- excluded from every figure below")
    ns = (20, 30) if quick else SWEEP_N
    rows, refs = sweep(ns, {2: IMPLICIT_STEPS[2][:4], 3: IMPLICIT_STEPS[3][:2]} if quick else IMPLICIT_STEPS,
                       (1,) if quick else VERLET_FACTORS, progress=quiet)
    conv = n_convergence((20, 30, 50) if quick else CONVERGENCE_N)
    batch = batch_throughput(batches=(1, 16) if quick else BATCHES)
    head = headline(rows, ns=(30,) if quick else (30, 50))
    prof = (profile(30, head[0]["implicit_steps"], 3 if head[0]["implicit"] == method("implicit", 3) else 2)
            if head else profile(30))
    field_rounds = 9 if quick else 25
    fields = [r for b in FIELD_BATCHES   # about as many swimmer-beats per round at each batch
              for r in field_costs(30, rounds=field_rounds, beats=max(1, (4 if quick else 20) // b), batch=b)]
    kernels = kernel_comparison(quick)
    result = {"kernels": kernels, "profile": prof, "fields": fields, "compile_s": comp, "reference": {str(k): v for k, v in refs.items()}, "sweep": rows,
              "n_convergence": conv, "batch": batch, "headline": head,
              "settings": {"beats": BEATS, "transient": TRANSIENT, "reference_steps": REFERENCE_STEPS,
                           "scene": SCENE, "threads_for_sweep": 1}}
    if as_json:
        print(json.dumps(result, indent=1))
        return 0
    print()
    print(format_table([{"N": n, **v} for n, v in refs.items()],
                       [("N", "N", None), ("omega1_tau", "Omega1 tau (ref)", ".6f"),
                        ("speed", "speed (ref)", ".6f"), ("change_from_half_steps", "change vs half steps", "+.2e")],
                       f"Reference: implicit at {REFERENCE_STEPS} steps/beat, {BEATS} beats, fit after {TRANSIENT}"))
    print()
    print(format_table(rows, [("N", "N", None), ("integrator", "integrator", None),
                              ("steps_per_beat", "steps/beat", None), ("omega1_tau", "Omega1 tau", ".6f"),
                              ("omega1_err", "Omega1 err", "+.3%"), ("speed_err", "speed err", "+.3%"),
                              ("order", "order", ".2f"), ("beats_per_s", "beats/s (1 core)", ".1f"),
                              ("s_per_beat", "s/beat", ".2e"), ("bead_steps_per_s", "bead-steps/s", ".2e"),
                              ("subdivided", "steps subdivided", ".1e")],
                       "Speed-accuracy sweep (one core; order = observed order in dt to the next row)"))
    print()
    print(format_table(conv["rows"], [("N", "N", None), ("omega1_tau", "Omega1 tau", ".6f"),
                                      ("rel_to_inf", "vs N->inf", "+.2%")],
                       f"Discretisation in N (converged dt): Omega1(N->inf) = {conv['omega1_inf']:.6f} "
                       f"(Richardson, error ~ b^{conv['order_in_b']:.2f})"))
    print()
    print(format_table(batch, [("threads", "threads", None), ("B", "batch", None),
                               ("beats_per_s", "beats/s", ".0f"), ("per_core", "beats/s/core", ".0f"),
                               ("scaling", "vs 1 thread", ".2f")],
                       "Batch throughput, implicit, N = 30, default steps/beat"))
    print()
    print(format_table(head, [("N", "N", None), ("implicit", "implicit", None), ("implicit_steps", "steps", None),
                              ("implicit_err", "its Omega1 err", "+.2%"),
                              ("implicit_beats_per_s", "implicit beats/s", ".1f"),
                              ("verlet_steps", "verlet steps", None),
                              ("verlet_beats_per_s", "verlet beats/s", ".3f"), ("ratio", "RATIO", ".0f")],
                       f"Headline: implicit at <= {ACCURACY:.0%} Omega1 error vs verlet at its converged setting"))
    print()
    print(format_table(fields, [("B", "batch", None), ("field", "field", None),
                                ("beats_per_s", "beats/s (1 core)", ".0f"),
                                ("cost_vs_linear", "cost per beat vs linear", "+.1%"),
                                ("newton_per_step", "Newton its/step", ".2f")],
                       f"Field cost, implicit, N = 30, default steps/beat, batches {' and '.join(map(str, FIELD_BATCHES))}"
                       f" (beats/s of all swimmers together, one thread; cost: median over {field_rounds} interleaved rounds of the time ratio)"))
    print()
    def err(order, steps=None):
        steps = steps or IMPLICIT_DEFAULT_STEPS[order]
        hit = [r for r in rows if r["N"] == 30 and r["integrator"] == method("implicit", order)
               and r["steps_per_beat"] == steps]
        return f"BDF{order} at {steps} steps {hit[0]['omega1_err']:+.3%}" if hit else f"BDF{order}: n/a"
    print(format_table(kernels["rows"], [("case", "case", None), ("old", "today's beats/s", ".0f"),
                                         ("new", "batched beats/s", ".0f"), ("ratio", "RATIO", ".2f"),
                                         ("bdf3", "batched BDF3 beats/s", ".0f"),
                                         ("bdf3_ratio", "RATIO BDF3", ".2f"),
                                         ("bdf3_fewest", f"BDF3 at {BDF3_FEWEST_STEPS} steps beats/s", ".0f"),
                                         ("bdf3_fewest_ratio", f"RATIO BDF3 {BDF3_FEWEST_STEPS}", ".2f"),
                                         ("old_us_per_swimmer_beat", "today us/swimmer-beat", ".0f"),
                                         ("new_us_per_swimmer_beat", "batched us/swimmer-beat", ".0f"),
                                         ("new_us_per_bead_beat", "batched us/bead-beat", ".2f"),
                                         ("bdf3_us_per_swimmer_beat", "BDF3 us/swimmer-beat", ".0f"),
                                         ("bdf3_us_per_bead_beat", "BDF3 us/bead-beat", ".2f"),
                                         ("bdf3_per_bead_vs_30", "BDF3 per bead-beat vs N = 30", ".2f"),
                                         ("bdf3_newton_per_step", "BDF3 Newton its/step", ".2f"),
                                         ("bdf3_per_iteration_vs_30", "BDF3 per bead-iteration vs N = 30", ".2f"),
                                         ("bdf3_us_per_bead_iteration", "BDF3 us/bead/Newton it", ".4f"),
                                         ("old_vs_1_thread", "today vs 1 thread", ".2f"),
                                         ("new_vs_1_thread", "batched vs 1 thread", ".2f"),
                                         ("bdf3_vs_1_thread", "BDF3 vs 1 thread", ".2f")],
                       f"Batched kernel against today's (implicit BDF2, N = 30 unless given, each order's default "
                       f"steps/beat; beats/s of all swimmers together, medians over {KERNEL_ROUNDS} interleaved "
                       f"rounds, a RATIO the median of the rounds' ratios, BDF3's cost per bead-beat and per bead and Newton "
                       f"iteration against N = 30 the same, every N timed in turn in each round; Omega1 err at N = 30: {err(2)}, the same "
                       f"for both kernels, {err(3)}, {err(3, BDF3_FEWEST_STEPS)}; both kernels bit for bit identical at either order = "
                       f"{kernels['identical']})"))
    p = kernels["bead_exponent"]
    print(f"BDF3, batch 64, N = {p['N'][0]} .. {p['N'][1]}: cost per swimmer-beat ~ N^{p['per_beat']:.3f}, per "
          f"swimmer and Newton iteration ~ N^{p['per_iteration']:.3f} (least squares in log-log; 1 = linear in N)")
    print()
    u = prof["us_per_call"]
    print(f"Profile, implicit BDF{prof['order']}, N = {prof['N']}, {prof['steps_per_beat']} steps/beat, one swimmer: "
          f"{prof['newton_per_step']:.2f} Newton iterations per step; microseconds per call: "
          f"forces {u['forces']:.2f}, Jacobian assembly {u['assembly']:.2f}, assembly + banded LU "
          f"{u['assembly+factor']:.2f}, triangular solves {u['triangular solves']:.2f}. A full Newton "
          f"iteration costs {prof['us_per_full_newton_iteration']:.2f} us: at most "
          f"{prof['us_per_beat_if_all_full_newton']:.0f} us of Newton work per beat (less where chord "
          f"iterations skip the factorisation). Measured {prof['us_per_beat_measured']:.0f} us per beat "
          f"= {prof['beats_per_s']:.0f} beats/s; the rest is per-step set-up (predictor, viscosity and "
          f"friction blocks, the strain check) and sampling.")
    return 0
