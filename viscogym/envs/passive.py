"""The passive benchmark through the environment: Omega(theta) of ViscotaxisPaper-v0 at C0 = 0.

For each alpha, one native vector env holds one swimmer per start angle; every step applies the
action 0 (C0 = 0). Omega is fitted from the observations alone: theta = atan2(sin, cos) of each
observation (the beat-averaged polarity angle), unwrapped over the episode, least-squares slope
against time after ``transient`` beats. The first observation (the reset's warm-up beat from the
straight rod) is beat 0, so the beats 0 .. beats of an episode are those ``viscogym measure``
simulates from the rod. Omega1 is the least-squares slope (through the origin) of Omega against
alpha cos(theta_mid), theta_mid the fitted theta at the middle of the window. Paper:
Omega1 tau = 0.02196. Units: tau = 1 (rad per beat), L = 1.

    viscogym passive [--angles 8] [--alphas 0.2 0.4] [--beats 12] [--plot out/passive.png]
"""
from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

from viscogym.analysis.theory import PAPER_OMEGA1_TAU
from viscogym.utils import files
from viscogym.utils.angles import wrap
from viscogym.utils.tables import format_table

TOLERANCE = 0.03
"""Relative agreement with :data:`PAPER_OMEGA1_TAU` the benchmark requires."""

ENV_ID = "ViscotaxisPaper-v0"


def start_angles(n: int) -> np.ndarray:
    """n angles evenly spaced over [-pi, pi), offset by half a spacing (never exactly +-pi/2)."""
    return -math.pi + (np.arange(n) + 0.5) * (2.0 * math.pi / n)


def run_passive(angles: int | np.ndarray = 8, alphas=(0.2, 0.4), beats: int = 12, transient: int = 2,
                env_id: str = ENV_ID, **env_kwargs) -> dict:
    """Run the benchmark; returns ``rows`` (one dict per swimmer: alpha, theta0, theta_mid, omega,
    x = alpha cos theta_mid, omega1), ``omega1`` (least squares), ``rel_error`` against the paper,
    ``passed`` (within :data:`TOLERANCE`), ``beats``, ``transient``, ``beads`` and ``wall_s``."""
    import gymnasium as gym

    from viscogym.analysis import fits as analysis
    from viscogym import registration  # noqa: F401  (registers env_id)

    thetas = start_angles(angles) if np.ndim(angles) == 0 else np.asarray(angles, dtype=float)
    if beats < transient + 2:
        raise ValueError(f"beats = {beats}: need at least transient + 2 = {transient + 2} to fit a slope")
    rows, beads, wall = [], None, 0.0
    base_overrides = dict(env_kwargs.pop("overrides", None) or {})
    for alpha in alphas:
        overrides = {**base_overrides, "field.alpha": float(alpha)}
        venv = gym.make_vec(env_id, num_envs=len(thetas), vectorization_mode="vector_entry_point",
                            max_beats=beats, overrides=overrides, **env_kwargs)
        beads = venv.unwrapped.scene.flagellum.beads
        t0 = time.perf_counter()
        obs, _ = venv.reset(seed=0, options={"theta": thetas})
        series = [obs]
        zero = np.zeros((len(thetas), 1), dtype=np.float32)
        for _ in range(beats):
            obs, _, terminated, truncated, info = venv.step(zero)
            if np.any(info["diverged"]):
                from viscogym.simulation.swimmers import SimulationDiverged

                bad = np.flatnonzero(info["diverged"])
                raise SimulationDiverged(int(info["beat"][bad[0]]), f"alpha = {alpha}, start angles "
                                         f"{np.round(thetas[bad], 3).tolist()}: {info['reason'][bad[0]]}", bad)
            series.append(obs)
        wall += time.perf_counter() - t0
        venv.close()
        obs = np.stack(series, axis=1).astype(float)            # (angles, beats + 1, 3)
        theta_beats = np.unwrap(np.arctan2(obs[..., 1], obs[..., 0]), axis=-1)
        omega, theta_mid = analysis.rotation_rate(theta_beats, transient)
        for th0, om, tm in zip(thetas, omega, theta_mid):
            x = alpha * math.cos(tm)
            rows.append({"alpha": float(alpha), "theta0": float(th0), "theta_mid": float(tm), "omega": float(om),
                         "x": x, "omega1": om / x if abs(x) > 1e-3 * abs(alpha) else None})
    x = np.array([r["x"] for r in rows])
    om = np.array([r["omega"] for r in rows])
    omega1 = float((x * om).sum() / (x * x).sum())
    rel = omega1 / PAPER_OMEGA1_TAU - 1.0
    return {"rows": rows, "omega1": omega1, "rel_error": rel, "passed": abs(rel) <= TOLERANCE,
            "beats": beats, "transient": transient, "beads": beads, "wall_s": wall}


def report(result: dict) -> str:
    """The benchmark's table and its verdict line."""
    table = format_table(result["rows"], [("alpha", "alpha", ".2f"), ("theta0", "theta0", ".3f"),
                                          ("theta_mid", "theta_mid", ".3f"), ("omega", "Omega tau", ".6f"),
                                          ("x", "alpha cos", ".4f"), ("omega1", "Omega1 tau", ".5f")])
    return (table + f"\nOmega1 tau = {result['omega1']:.5f} (least squares of Omega on alpha cos theta); "
            f"paper {PAPER_OMEGA1_TAU}: {100 * result['rel_error']:+.2f}% "
            f"({'within' if result['passed'] else 'OUTSIDE'} {TOLERANCE:.0%})")


def plot(result: dict, path: str | Path) -> Path:
    """Omega(theta) with the fit Omega1 alpha cos theta (left) and Omega against Omega1 alpha cos theta (right)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import MaxNLocator

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    o1 = result["omega1"]
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(10, 4.2), constrained_layout=True)
    grid = np.linspace(-math.pi, math.pi, 200)
    alphas = sorted({r["alpha"] for r in result["rows"]})
    for k, alpha in enumerate(alphas):
        colour = f"C{k}"
        rows = [r for r in result["rows"] if r["alpha"] == alpha]
        tm = wrap([r["theta_mid"] for r in rows])
        om = np.array([r["omega"] for r in rows])
        ax.plot(tm, om, "o", color=colour, label=f"simulation, alpha = {alpha:g}")
        ax.plot(grid, o1 * alpha * np.cos(grid), "-", color=colour, lw=1,
                label=f"Omega1 alpha cos theta, alpha = {alpha:g}")
        bx.plot(o1 * alpha * np.cos(tm), om, "o", color=colour, label=f"alpha = {alpha:g}")
    lim = 1.1 * max(abs(r["omega"]) for r in result["rows"])
    bx.plot([-lim, lim], [-lim, lim], "k--", lw=1, label="Omega = Omega1 alpha cos theta")
    ax.set_xlabel("beat-averaged polarity angle theta (rad)")
    ax.set_ylabel("rotation rate Omega tau (rad per beat)")
    ax.set_title(f"{ENV_ID}, C0 = 0, N = {result['beads']}")
    ax.legend(fontsize=8)
    bx.set_xlabel("Omega1 alpha cos theta  (rad per beat)")
    bx.set_ylabel("rotation rate Omega tau (rad per beat)")
    bx.set_title(f"Omega1 tau = {o1:.5f} (paper {PAPER_OMEGA1_TAU}, {100 * result['rel_error']:+.1f}%)")
    bx.legend(fontsize=8)
    bx.xaxis.set_major_locator(MaxNLocator(5))
    files.save_figure(fig, path, dpi=120)
    plt.close(fig)
    return path
