"""Refactoring pins: a few trajectories of every shipped scene and env id, and the measure output.

This is not a physics test (those compare against independent references): it pins behaviour so
that a redesign, a faster kernel or a moved module can be shown to change nothing. The numbers in
``pins.json`` were written by ``python -m tests.regression.pins --write`` before the code they
guard was restructured; regenerate them only for a change that is meant to alter results, and say
so in the commit message.
"""
from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

PIN_FILE = Path(__file__).with_name("pins.json")
SCENES = ("paper-symmetric", "viscotaxis", "viscotaxis-random-gradient", "viscotaxis-paper")
ENV_IDS = ("Viscotaxis-v0", "ViscotaxisRandomGradient-v0", "ViscotaxisPaper-v0")
MORE_ENV_IDS = ("ViscotaxisNoisy-v0", "ViscotaxisEgocentric-v0", "ViscotaxisLandscape-v0")
"""Pinned later (noise, sensing without a compass, grid landscapes), in the ``more`` section."""
SPP_ENV_IDS = ("Viscotaxis-v0", "ViscotaxisEgocentric-v0", "ViscotaxisLandscape-v0")
"""Pinned through the calibrated orientation model (``model="spp"``)."""
TOLERANCE_OVERRIDES = ["integrator.tolerance=0.002", "run.beats=4", "run.transient=1"]
GRID_NODES = 16
STARTS = ((0.0, 0.0, 0.0), (1.0, 0.3, -0.2))         # (theta, x, y) of the two swimmers
MEASURE_OVERRIDES = ["run.beats=4", "run.transient=1"]


def _scene_beats(scene) -> int:
    return 1 if scene.integrator.kind == "verlet" else 3


def _env_rows(env_id: str, actions: np.ndarray, **kwargs) -> dict:
    """Observations, rewards and the end's centre of a single env and of a 3-env vector env."""
    import gymnasium as gym

    env = gym.make(env_id, **kwargs)
    obs, info = env.reset(seed=11)
    rows, rewards = [obs.tolist()], []
    for a in actions[:, 0]:
        obs, r, _, _, info = env.step(a)
        rows.append(obs.tolist())
        rewards.append(float(r))
    single = {"obs": rows, "rewards": rewards, "com": np.asarray(info["com"]).tolist()}
    venv = gym.make_vec(env_id, num_envs=3, vectorization_mode="vector_entry_point", **kwargs)
    obs, _ = venv.reset(seed=5)
    rows, rewards = [obs.tolist()], []
    for a in actions:
        obs, r, _, _, _ = venv.step(a)
        rows.append(obs.tolist())
        rewards.append(r.tolist())
    return {"env": single, "vector_env": {"obs": rows, "rewards": rewards}}


def _grid_file_scene(folder: Path):
    """viscotaxis.toml on a grid read from a file: ln eta = 0.4 y + 0.05 x^2 on GRID_NODES^2 nodes."""
    from viscogym.simulation import load_scene

    h = 0.5
    x = (np.arange(GRID_NODES) - GRID_NODES / 2) * h
    eta = np.exp(0.4 * x[:, None] + 0.05 * x[None, :] ** 2)   # rows along y, columns along x
    path = folder / "grid.npy"
    np.save(path, eta)
    return load_scene("viscotaxis", ["field.kind=grid", f"field.grid_file={path}", f"field.spacing={h}"])


def collect_more() -> dict:
    """The pins added after the first set: tolerance mode, the orientation model, noise, egocentric
    sensing, landscapes and a grid file."""
    import tempfile

    import viscogym  # noqa: F401  (registers the ids)
    from viscogym.analysis.measure import measure, steps_for_tolerance
    from viscogym.simulation import Swimmers, load_scene

    actions = np.random.default_rng(7).uniform(-1, 1, (4, 3, 1)).astype(np.float32)
    out: dict = {"envs": {k: _env_rows(k, actions) for k in MORE_ENV_IDS},
                 "spp_envs": {k: _env_rows(k, actions, model="spp") for k in SPP_ENV_IDS}}
    scene = load_scene("viscotaxis", TOLERANCE_OVERRIDES)
    tolerance = measure(scene)
    tolerance.pop("wall_s")
    out["tolerance_measure"] = {**tolerance, "steps_per_beat": Swimmers(scene, batch=1, steps_for_tolerance=steps_for_tolerance).steps_per_beat}
    with tempfile.TemporaryDirectory() as folder:
        scene = _grid_file_scene(Path(folder))
        sw = Swimmers(scene, batch=len(STARTS))
        sw.reset(np.array([s[0] for s in STARTS]), np.array([s[1:] for s in STARTS]))
        samples = sw.advance(3)
        out["grid_file"] = {"pos": sw.pos.tolist(), "theta": samples.theta[:, -1].tolist(),
                            "com": samples.com[:, -1].tolist()}
    return out


def collect() -> dict:
    import gymnasium as gym

    import viscogym  # noqa: F401  (registers the ids)
    from viscogym.analysis.measure import measure
    from viscogym.simulation import Swimmers, load_scene

    out: dict = {"scenes": {}, "envs": {}, "vector_envs": {}, "measure": {}}
    for name in SCENES:
        scene = load_scene(name)
        sw = Swimmers(scene, batch=len(STARTS))
        sw.reset(np.array([s[0] for s in STARTS]), np.array([s[1:] for s in STARTS]))
        samples = sw.advance(_scene_beats(scene))
        out["scenes"][name] = {"pos": sw.pos.tolist(), "theta": samples.theta[:, -1].tolist(),
                               "com": samples.com[:, -1].tolist()}
        out["measure"][name] = measure(load_scene(name, MEASURE_OVERRIDES))
        out["measure"][name].pop("wall_s")
    actions = np.random.default_rng(7).uniform(-1, 1, (4, 3, 1)).astype(np.float32)
    for env_id in ENV_IDS:
        env = gym.make(env_id)
        obs, info = env.reset(seed=11)
        rows = [obs.tolist()]
        rewards = []
        for a in actions[:, 0]:
            obs, r, _, _, info = env.step(a)
            rows.append(obs.tolist())
            rewards.append(r)
        out["envs"][env_id] = {"obs": rows, "rewards": rewards, "com": info["com"].tolist()}
        venv = gym.make_vec(env_id, num_envs=3, vectorization_mode="vector_entry_point")
        obs, _ = venv.reset(seed=5)
        rows = [obs.tolist()]
        rewards = []
        for a in actions:
            obs, r, _, _, _ = venv.step(a)
            rows.append(obs.tolist())
            rewards.append(r.tolist())
        out["vector_envs"][env_id] = {"obs": rows, "rewards": rewards}
    out["more"] = collect_more()
    return out


def differences(a, b, path: str = "", rtol: float = 1e-12, atol: float = 1e-12) -> list[str]:
    """Where the nested structures a and b differ by more than rtol |b| + atol (as strings)."""
    if isinstance(b, dict):
        if not isinstance(a, dict) or set(a) != set(b):
            return [f"{path}: keys {sorted(a) if isinstance(a, dict) else a!r} != {sorted(b)}"]
        return [d for k in b for d in differences(a[k], b[k], f"{path}.{k}", rtol, atol)]
    if isinstance(b, list):
        if not isinstance(a, list) or len(a) != len(b):
            return [f"{path}: length differs"]
        return [d for i, (x, y) in enumerate(zip(a, b)) for d in differences(x, y, f"{path}[{i}]", rtol, atol)]
    if isinstance(b, float) and isinstance(a, (int, float)) and a is not None:
        if not (math.isfinite(a) and abs(a - b) <= rtol * abs(b) + atol):
            return [f"{path}: {a!r} != {b!r}"]
        return []
    return [] if a == b else [f"{path}: {a!r} != {b!r}"]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true", help="overwrite pins.json with the current results")
    args = parser.parse_args(argv)
    got = collect()
    if args.write:
        PIN_FILE.write_text(json.dumps(got, indent=1) + "\n")
        print(f"wrote {PIN_FILE}")
        return 0
    diffs = differences(got, json.loads(PIN_FILE.read_text()))
    print("\n".join(diffs[:20]) if diffs else "all pins hold")
    return 1 if diffs else 0


if __name__ == "__main__":
    raise SystemExit(main())
