"""Throughput of the environments in env steps (beats) per second, and their Python overhead.

    viscogym bench env [--env Viscotaxis-v0] [--episodes 64] [--beats 100] [--beads N] [--quick] [--json]

Configurations: one env (``gym.make``, default wrappers); gymnasium's SyncVectorEnv of 16; the
native vector env of 16 and of 64. Every configuration computes the same workload: ``episodes``
episodes (seeds 0, 1, ...) of ``beats`` steps with the same random actions, run as rounds of
num_envs episodes at a time. The cost of a beat depends on the swimmer's state (the viscosity it
has reached changes the Newton iterations per step), so equal workloads are what make the rates
comparable. The resets (with their warm-up beat) are not timed; the kernels are compiled first.

The physics time is the wall time inside ``Swimmers.advance`` (summed over the sub-environments
for SyncVectorEnv); the Python overhead is (step wall time - physics time) / physics time.
"""
from __future__ import annotations

import json
import os
import time
import warnings

import numpy as np

from viscogym.utils.tables import format_table

CONFIGS = (("single env", "single", 1), ("SyncVectorEnv x16", "sync", 16),
           ("native vector x16", "native", 16), ("native vector x64", "native", 64))
SPEEDUP_GOAL = 1.8      # native x64 over one env, on 2 cores
OVERHEAD_GOAL = 0.05    # Python overhead per step relative to the physics time


def _engines(env, kind):
    if kind == "single":
        return [env.unwrapped.engine]
    if kind == "sync":
        return [e.unwrapped.engine for e in env.envs]
    return [env.unwrapped.engine]


def measure(env_id: str, kind: str, num: int, episodes: int = 64, beats: int = 100, seed: int = 0,
            **env_kwargs) -> dict:
    """Beats per second and Python overhead of one configuration (see the module docstring)."""
    import gymnasium as gym

    from viscogym import registration  # noqa: F401

    if episodes % num:
        raise ValueError(f"episodes = {episodes} must be a multiple of num_envs = {num}")
    env_kwargs = {"max_beats": beats + 1, **env_kwargs}      # no truncation inside the timed steps
    if kind == "single":
        env = gym.make(env_id, **env_kwargs)
    else:
        mode = "sync" if kind == "sync" else "vector_entry_point"
        env = gym.make_vec(env_id, num_envs=num, vectorization_mode=mode, **env_kwargs)
    actions = np.random.default_rng(seed).uniform(-1, 1, (beats, episodes, 1)).astype(np.float32)
    env.reset(seed=seed)                     # compile outside the timing
    env.step(actions[0, 0] if kind == "single" else actions[0, :num])
    batches = _engines(env, kind)
    wall = physics = 0.0
    for first in range(0, episodes, num):
        env.reset(seed=seed + first)
        phys0 = sum(b.physics_seconds for b in batches)
        block = actions[:, first] if kind == "single" else actions[:, first:first + num]
        t0 = time.perf_counter()
        for a in block:
            env.step(a)
        wall += time.perf_counter() - t0
        physics += sum(b.physics_seconds for b in batches) - phys0
    env.close()
    total = episodes * beats
    return {"config": kind, "num_envs": num, "beats": total, "wall_s": wall, "beats_per_s": total / wall,
            "physics_s": physics, "overhead": (wall - physics) / physics if physics > 0 else None}


def run_bench(env_id: str = "Viscotaxis-v0", episodes: int = 64, beats: int = 100, configs=CONFIGS,
              **env_kwargs) -> list[dict]:
    results = []
    for label, kind, num in configs:
        r = measure(env_id, kind, num, episodes, beats, **env_kwargs)
        r["label"] = label
        results.append(r)
    return results


QUICK_CONFIGS = (("single env", "single", 1), ("native vector x16", "native", 16))

EARLIER_PATH = ({"integrator.order": 2}, "per-swimmer")
"""The integrator path every env ran up to package 0.1.0 (commit 07d4b9d): BDF2 at its default 128
steps per beat, one swimmer at a time (the per-swimmer kernel). The default is BDF3 in the batched
kernel (96 steps per beat)."""
DEFAULT_GOALS = {1: 2.5, 64: 5.0}
"""The default's beats/s over the earlier path's, one thread, by number of swimmers."""


def _passive_env(env_id: str, num: int, overrides: dict, kernel: str, beats: int, **env_kwargs):
    """A warmed-up env of ``num`` swimmers (a single env for 1, the native vector env else) with
    room for ``beats`` more beats, its zero action and its engine."""
    import gymnasium as gym

    from viscogym import registration  # noqa: F401

    kw = {"overrides": overrides, "max_beats": 10 * beats + 10, **env_kwargs}
    with warnings.catch_warnings():          # the warning about the registered limit: it is raised below
        warnings.simplefilter("ignore")
        env = (gym.make(env_id, max_episode_steps=10 * beats + 10, **kw) if num == 1
               else gym.make_vec(env_id, num_envs=num, vectorization_mode="vector_entry_point", **kw))
    engine = env.unwrapped.engine
    engine.swimmers.use_kernel(kernel)
    env.reset(seed=0)
    action = np.zeros(1 if num == 1 else (num, 1), dtype=np.float32)
    env.step(action)                           # compiled before the timing
    return env, action


def default_against_earlier(env_id: str = "Viscotaxis-v0", nums=(1, 64), beats: int = 20, rounds: int = 5,
                            **env_kwargs) -> list[dict]:
    """Beats per second of the default env against :data:`EARLIER_PATH`, passive (action 0), on one
    thread: each round steps ``beats`` beats of either in turn; rates are medians over the rounds,
    the ratio the median of the rounds' ratios (both measured in one run, so the machine's load
    moves them together)."""
    import numba

    threads = numba.get_num_threads()
    numba.set_num_threads(1)
    rows = []
    try:
        for num in nums:
            steps = 3 * beats if num == 1 else max(2, beats // 4)      # about 0.1 s and 0.5 s a round
            envs = {"default": _passive_env(env_id, num, {}, "batched", rounds * steps, **env_kwargs),
                    "earlier": _passive_env(env_id, num, EARLIER_PATH[0], EARLIER_PATH[1], rounds * steps,
                                            **env_kwargs)}
            rates = {k: [] for k in envs}
            for _ in range(rounds):
                for name, (env, action) in envs.items():
                    t0 = time.perf_counter()
                    for _ in range(steps):
                        env.step(action)
                    rates[name].append(num * steps / (time.perf_counter() - t0))
            for env, _ in envs.values():
                env.close()
            ratio = float(np.median(np.array(rates["default"]) / np.array(rates["earlier"])))
            rows.append({"swimmers": num, "default": float(np.median(rates["default"])),
                         "earlier": float(np.median(rates["earlier"])), "ratio": ratio,
                         "goal": f">= {DEFAULT_GOALS[num]:g}x" if num in DEFAULT_GOALS else None})
    finally:
        numba.set_num_threads(threads)
    return rows


def run(env_id: str = "Viscotaxis-v0", episodes: int | None = None, beats: int | None = None,
        beads: int | None = None, quick: bool = False, as_json: bool = False) -> int:
    """Print the table (or JSON) of :func:`run_bench`; ``quick``: 16 episodes x 20 beats, two configurations."""
    import numba

    from viscogym.registration import ENVIRONMENTS
    from viscogym.simulation import load_scene

    episodes = episodes or (16 if quick else 64)
    beats = beats or (20 if quick else 100)
    configs = QUICK_CONFIGS if quick else CONFIGS
    kwargs = {} if beads is None else {"beads": beads}
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    results = run_bench(env_id, episodes, beats, configs, **kwargs)
    against = default_against_earlier(env_id, beats=4 if quick else 20, rounds=3 if quick else 5, **kwargs)
    if as_json:
        print(json.dumps({"configurations": results, "default_against_earlier": against}))
        return 0
    scene = load_scene(ENVIRONMENTS.get(env_id, env_id))
    n = beads or scene.flagellum.beads
    print(f"{env_id}: N = {n}, integrator {scene.integrator.kind}; {episodes} episodes x {beats} "
          f"beats per configuration; numba threads {numba.get_num_threads()}, {os.cpu_count()} CPUs, "
          f"load average {load:.2f} before the run (other processes on the cores slow the parallel "
          f"configurations most)")
    single = results[0]["beats_per_s"]
    for r in results:
        r["vs_single"] = r["beats_per_s"] / single
        r["overhead_pct"] = None if r["overhead"] is None else 100 * r["overhead"]
    print(format_table(results, [("label", "configuration", None), ("beats_per_s", "beats/s", ".0f"),
                                 ("vs_single", "vs single", ".2f"), ("overhead_pct", "Python overhead %", ".2f")]))
    widest = max(results, key=lambda r: r["num_envs"])
    worst = max(r["overhead"] for r in results if r["config"] != "sync")
    print(f"goals: {widest['label']} >= {SPEEDUP_GOAL}x single on 2 cores: {widest['vs_single']:.2f}x; "
          f"Python overhead < {OVERHEAD_GOAL:.0%} (single and native): {100 * worst:.2f} %")
    print()
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(format_table(against, [("swimmers", "swimmers", None), ("default", "default beats/s", ".0f"),
                                 ("earlier", "earlier path beats/s", ".0f"), ("ratio", "RATIO", ".2f"),
                                 ("goal", "goal", None)],
                       f"{env_id}, passive, one thread: the default (BDF{scene.bdf_order}, batched kernel) against "
                       f"the path of package 0.1.0 (BDF2 at 128 steps per beat, per-swimmer kernel), the same "
                       f"scene otherwise; median of interleaved rounds (load average {load:.2f} after the run)"))
    return 0
