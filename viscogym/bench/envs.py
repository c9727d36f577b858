"""Throughput of the environments in env steps (beats) per second, and their Python overhead.

    viscogym bench env [--env Viscotaxis-v0] [--episodes 64] [--beats 100] [--json]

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

import argparse
import json
import os
import sys
import time

import numpy as np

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

    from viscogym.envs import registration  # noqa: F401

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


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--env", default="Viscotaxis-v0", help="registered env id (default Viscotaxis-v0)")
    p.add_argument("--episodes", type=int, default=64, help="episodes per configuration, a multiple of 64 "
                                                              "(default 64)")
    p.add_argument("--beats", type=int, default=100, help="timed steps (beats) per episode (default 100)")
    p.add_argument("--beads", type=int, default=None, help="override N")
    p.add_argument("--json", action="store_true", help="print the results as one JSON list")


def run(args: argparse.Namespace) -> int:
    import numba

    from viscogym.envs.registration import ENVIRONMENTS
    from viscogym.simulation.scene import load_scene

    kwargs = {} if args.beads is None else {"beads": args.beads}
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    results = run_bench(args.env, args.episodes, args.beats, **kwargs)
    if args.json:
        print(json.dumps(results))
        return 0
    scene = load_scene(ENVIRONMENTS.get(args.env, args.env))
    n = args.beads or scene.flagellum.beads
    print(f"{args.env}: N = {n}, integrator {scene.integrator.kind}; {args.episodes} episodes x {args.beats} "
          f"beats per configuration; numba threads {numba.get_num_threads()}, {os.cpu_count()} CPUs, "
          f"load average {load:.2f} before the run (other processes on the cores slow the parallel "
          f"configurations most)")
    print(f"  {'configuration':<20} {'beats/s':>9} {'vs single':>9} {'Python overhead':>16}")
    single = results[0]["beats_per_s"]
    for r in results:
        over = "-" if r["overhead"] is None else f"{100 * r['overhead']:.2f} %"
        print(f"  {r['label']:<20} {r['beats_per_s']:>9.0f} {r['beats_per_s'] / single:>8.2f}x {over:>16}")
    native64 = next(r for r in results if r["config"] == "native" and r["num_envs"] == 64)
    speedup = native64["beats_per_s"] / single
    worst = max(r["overhead"] for r in results if r["config"] != "sync")
    print(f"  goals: native x64 >= {SPEEDUP_GOAL}x single on 2 cores: {speedup:.2f}x; "
          f"Python overhead < {OVERHEAD_GOAL:.0%} (single and native): {100 * worst:.2f} %")
    return 0


def main_env_bench(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="viscogym bench env", description=__doc__.split("\n\n")[0])
    add_arguments(parser)
    return run(parser.parse_args(argv))


if __name__ == "__main__":
    sys.exit(main_env_bench())
