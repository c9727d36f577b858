"""Compare every policy on the same seeded episodes: tables (stdout, CSV) and plots (PNG).

    python -m baselines.compare --budget     # train PPO from scratch (small budget) on Viscotaxis-v0 and
                                             # ViscotaxisRandomGradient-v0, shipped agents elsewhere; compare
    python -m baselines.compare --shipped    # the shipped agents (baselines/trained/): reproduces
                                             # baselines/results/comparison.csv bit for bit
    python -m baselines.compare --runs runs  # the models of python -m baselines.train (runs/<env-id>/seed<k>)

Per environment, every policy runs the same ``--episodes`` (100) episodes: one native vector env
reset with seed 1000000, so episode i has reset seed 1000000 + i for every policy. Policies:
passive (action 0), the best constant beat of each task (``constant``: the constant C0 of the
largest mean return in a sweep on training-side seeds, :mod:`baselines.constant`; it never steers),
the +y steering heuristic (Viscotaxis-v0, ViscotaxisNoisy-v0), the sensing
heuristic (Viscotaxis-v0, ViscotaxisRandomGradient-v0), the klinotaxis rule (ViscotaxisEgocentric-v0),
the oracle steering (ViscotaxisRandomGradient-v0, ViscotaxisEgocentric-v0: privileged, it reads the
true gradient direction, and without a compass the heading, from info) and every seed of every
trained algorithm (PPO, and RecurrentPPO ``ppo_lstm`` where shipped; deterministic actions), plus a
pooled row per algorithm (the per-episode mean over its seeds). The hand-made policies act on the native vector env; a PPO seed
acts on its training wrapper stack (:func:`baselines.wrappers.make_vec_env` of the config recorded
next to its model) over the same native vector env, seeded the same way, so every policy plays the
same episodes (:mod:`baselines.evaluation`). Columns:

- return: mean episode return ln(eta_end / eta_start) with its 95 % confidence interval over the
  episodes (Student's t);
- climb: displacement along the gradient direction per beat, (r_end - r_start) . d / beats, L/tau;
- efficiency: climb / v0, v0 the passive swimming speed at eta0, measured from the physics:
  ``viscogym.measure`` of the env's scene in a uniform field (speed after the transient; 0.14698 L/tau
  for N = 30). Printed with the passive episodes' own mean speed over their first 10 beats as a check;
- beats to 30 deg: beats until the heading is first within 30 degrees of the gradient (0: already at
  the reset observation), mean over the episodes that get there, and how many do.

- score: the normalised return (return - passive) / (ceiling - passive): 0 for the passive swimmer,
  1 at the ceiling (the unit of ``aggregate.csv``, :mod:`baselines.statistics`);
- agent (``source`` in the CSV): "rule" for a hand-made policy, "shipped" for an agent of
  ``baselines/trained``, "trained in this run" (``--budget``) or "run directory" (``--runs``);
- ceiling: the physics bound on the return (:func:`ceiling`: alpha Y(T), the climb Y of a swimmer
  heading straight up at the fastest speed there is at each viscosity), the same for every
  row of an env; the printed table shows it as its last row. ViscotaxisLandscape-v0 (:data:`LANDSCAPES`):
  the per-episode bound ln(eta_max / eta_start) + 1 (:func:`baselines.landscape.ceiling`), its mean
  over the episodes as ``ceiling`` and the half-width of its 95 % interval as ``ceiling_ci95``;
- top reached: episodes that ended before their last beat without diverging (reached the landscape's
  top region, which ends the episode; in a gradient task the bottom, eta <= env.min_eta, printed as
  "bottom reached"; 0 in the envs that never end early). The landscape's table
  shows it instead of climb, efficiency and beats to 30 deg, which need a gradient direction (NaN in
  its CSV rows).

With ``--shipped`` in the reference setting (100 episodes, the default seed and beats, every env)
the table is checked field by field against ``baselines/results/comparison.csv`` (found next to
this module); ``--reference FILE`` checks against FILE instead, in any setting. The exit status is
1 on any difference.

Outputs in ``--out``: ``comparison.csv`` (one row per env and policy, floats as repr, exact),
``episodes.csv`` (per-episode return and climb), ``aggregate.csv`` and ``aggregate.png`` (IQM, mean,
median and optimality gap over tasks and seeds with stratified-bootstrap intervals, performance
profiles, probabilities of improvement: :mod:`baselines.statistics`; ``--shipped`` checks them against
``results/aggregate.csv`` within :data:`baselines.statistics.ABS_TOLERANCE`), ``learning_curves.png``, ``trajectories_<env>.png``
(sample paths in the frame where the gradient points up, over ln eta), ``actions_<env>.png`` (action
against the angle to the gradient, every beat of every episode).
"""
from __future__ import annotations

import argparse
import csv
import math
import sys
import time
from pathlib import Path

import numpy as np

from viscogym.utils import files, tables

from . import constant
from . import policies as P
from . import statistics
from .statistics import write_csv
from .evaluation import EVAL_SEED, Episodes, mean_ci, rollout

ENVS = ("Viscotaxis-v0", "ViscotaxisRandomGradient-v0", "ViscotaxisNoisy-v0", "ViscotaxisEgocentric-v0",
        "ViscotaxisLandscape-v0")
LANDSCAPES = ("ViscotaxisLandscape-v0",)
"""Envs with a new random landscape per episode: a per-episode ceiling, no gradient direction."""
HAND_MADE = {"Viscotaxis-v0": ("passive", "constant", "heuristic", "sensing"),
             "ViscotaxisRandomGradient-v0": ("passive", "constant", "sensing", "oracle"),
             "ViscotaxisNoisy-v0": ("passive", "constant", "heuristic"),
             "ViscotaxisEgocentric-v0": ("passive", "constant", "klinotaxis", "oracle"),
             "ViscotaxisLandscape-v0": ("passive", "constant", "landscape")}
"""The hand-made rows of each task (``constant``: the best constant beat of its sweep, baselines/constant.py)."""
REFERENCES = ("passive", "constant", "heuristic", "sensing", "klinotaxis", "landscape", "oracle")
"""The hand-made policies the learned ones are compared with (``oracle`` privileged)."""
ALGO_LABELS = {"ppo": "PPO", "ppo_lstm": "PPO-LSTM", "sac": "SAC"}
"""Trained agents per algorithm (:data:`baselines.train.ALGOS`): rows ``<algo> seed<k>`` and
``<algo> (seeds pooled)``; shipped as ``trained/<env-id>/seed<k>.zip`` (ppo) and
``trained/<env-id>/<algo>_seed<k>.zip``."""
SHIPPED_DIR = Path(__file__).parent / "trained"
"""The shipped agents, ``<env-id>/seed<k>.{zip,json,csv}`` (package data)."""
RESULTS_DIR = Path(__file__).parent / "results"
"""The reference table ``comparison.csv``, ``episodes.csv`` and the plots (package data)."""
BUDGET_SEEDS = (0, 1)
BUDGET_ALGOS = ("ppo", "ppo_lstm")
"""The algorithms ``--budget`` may train (where their file has a section): SAC's update per few
transitions would take the main job past its time."""
BUDGET_TRAINED = ("Viscotaxis-v0", "ViscotaxisRandomGradient-v0")
"""The envs ``--budget`` trains PPO on from scratch (the README's main job keeps to its time); the
others are evaluated with their shipped agents."""
TABLE_FIELDS = ("env_id", "policy", "episodes", "beats", "return_mean", "return_ci95", "return_lo", "return_hi",
                "climb_mean", "climb_ci95", "efficiency", "beats_to_30deg_mean", "reached_30deg", "diverged",
                "passive_speed", "ceiling", "ceiling_ci95", "top_reached", "score", "source")
SAMPLE_PATHS = 8
MAX_EPISODES = 10_000
MAX_BEATS = 100_000


# ---------------------------------------------------------------------------------------- metrics
def passive_speed(env_id: str) -> float:
    """Passive swimming speed at eta0 of the env's swimmer (uniform field, C0 = 0), L / tau."""
    import gymnasium as gym

    from viscogym.analysis.measure import measure

    scene = gym.make(env_id).unwrapped.scene
    overrides = {"field.kind": "uniform", "field.alpha": 0.0, "flagellum.c0": 0.0, "run.beats": 12, "run.transient": 2}
    if scene.noise.rotational_diffusion:
        overrides["noise.rotational_diffusion"] = 0.0   # the swimming speed, not the diffusing displacement
    if scene.field.kind == "grid":                       # a uniform field has no landscape to draw, nor a top
        overrides.update({"env.random_landscape": False, "env.top_region": None})
    return float(measure(scene.with_overrides(overrides))["speed"])


def ceiling(env_id: str, v0: float, beats: int | None = None) -> float:
    """The physics bound on the episode return of a gradient task: :func:`exponential_ceiling` for
    the exponential field of the shipped tasks, ln(1 + alpha v0 T) for a linear one (below)."""
    import gymnasium as gym

    env = gym.make(env_id).unwrapped
    T = int(beats or env.engine.max_beats)
    if env.scene.field.kind == "exponential":
        return exponential_ceiling(env.scene, T)
    return linear_ceiling(env.scene.field.alpha, v0, T)


def exponential_ceiling(scene, beats: int, substeps: int = 8) -> float:
    """The bound on ln(eta_end / eta_start) in the field ln eta = alpha s (s along the gradient, L):
    alpha Y(T), where Y climbs straight up at the fastest speed there is at each height,
    dY/dt = v_max(Sp^4 exp(alpha Y)), Y(0) = 0, T = ``beats`` tau.

    v_max(Sp^4) is the largest beat-averaged speed over C0 of the orientation model's calibration
    table of the scene's flagellum (the bead chain measured at 384 steps per beat, C0 L from -1 to
    1, log10 Sp^4 from 0 to 4; the largest is at C0 = 0 at every Sp^4 of the table), linear in
    log10 Sp^4 between its nodes, 0.25 decades apart (a bound to that resolution), and held at its
    last node beyond (an upper bound: the speed keeps falling with Sp^4). A swimmer's
    climb rate never exceeds its speed, and that never exceeds v_max at its eta: after the last time
    t* it is at s = 0 it stays above, so s(T) <= Y(T - t*) <= Y(T), whatever it does. Integrated by
    the midpoint rule, ``substeps`` per beat (Y changes by < 0.15 L per beat)."""
    from viscogym.simulation.rates import find_table, table_axis

    table = find_table(scene)
    sigma = table_axis(table, "log10_sp4")
    vmax = np.max(np.asarray(table["speed"], dtype=float), axis=1)
    alpha, sp4 = abs(scene.field.alpha), scene.flagellum.sp4

    def speed(y: float) -> float:
        return float(np.interp(math.log10(sp4) + alpha * y / math.log(10.0), sigma, vmax))

    y, dt = 0.0, 1.0 / substeps
    for _ in range(beats * substeps):
        y += dt * speed(y + 0.5 * dt * speed(y))
    return alpha * y


def linear_ceiling(alpha: float, v0: float, T: int) -> float:
    """The physics bound on the episode return in a linear field, ln(1 + alpha v0 T).

    The field is eta = eta0 (1 + alpha s), s the position along the gradient (L), and the swimmer
    starts at s = 0. Its speed never exceeds v0, the passive speed at eta0, where eta >= eta0
    (it falls with eta: Sp^4 grows, the beat's amplitude shrinks; baselines/README.md has the
    measurements). After the last time t* it is at s = 0 it stays where eta > eta0, so
    s(T) <= v0 (T - t*) <= v0 T and ln(eta_end / eta0) <= ln(1 + alpha v0 T), whatever it does
    (below eta0 it may swim faster, but it must come back to s = 0 first). alpha is the field's,
    T = ``beats`` (default the env's max_beats, 200). The reward counts from the end of the reset's
    warm-up beat, whose centre is within ~0.05 L of the start: a correction of order alpha x 0.05 =
    0.02 at most, and of either sign (baselines/README.md)."""
    return math.log1p(alpha * v0 * T)


def episode_speed(ep: Episodes, beats: int = 10) -> float:
    """Mean centre-of-mass displacement per beat over the first ``beats`` beats (eta ~ eta0 there)."""
    k = min(beats, int(ep.length.min()))
    step = np.linalg.norm(np.diff(ep.com[:, :k + 1], axis=1), axis=-1)
    return float(step.mean())


def summarise(ep: Episodes, v0: float, returns=None, climb=None, name=None, bound: float = float("nan"),
              bound_ci: float = float("nan")) -> dict:
    returns = ep.returns() if returns is None else returns
    climb = ep.climb() if climb is None else climb
    m, h = mean_ci(returns)
    cm, ch = mean_ci(climb)
    t30 = ep.beats_to_heading()
    reached = np.isfinite(t30)
    return {"env_id": ep.env_id, "policy": name or ep.policy, "episodes": ep.n, "beats": int(ep.com.shape[1] - 1),
            "return_mean": m, "return_ci95": h, "return_lo": m - h, "return_hi": m + h,
            "climb_mean": cm, "climb_ci95": ch, "efficiency": cm / v0,
            "beats_to_30deg_mean": float(t30[reached].mean()) if reached.any() else float("nan"),
            "reached_30deg": int(reached.sum()), "diverged": int(ep.diverged.sum()), "passive_speed": v0,
            "ceiling": bound, "ceiling_ci95": bound_ci, "top_reached": int(top_reached(ep).sum())}


def top_reached(ep: Episodes) -> np.ndarray:
    """Per episode: it ended before its last beat without diverging (terminated: the landscape's
    top, or in a gradient task the bottom, eta <= env.min_eta)."""
    return (ep.length < ep.com.shape[1] - 1) & ~ep.diverged


# ------------------------------------------------------------------------------------------ tables
def format_table(rows: list[dict]) -> str:
    """The comparison as an aligned table (:func:`viscogym.utils.tables.format_table`)."""
    cells = [{"policy": r["policy"], "return": f"{r['return_mean']:.3f} [{r['return_lo']:.3f}, {r['return_hi']:.3f}]",
              "climb": r["climb_mean"], "efficiency": r["efficiency"],
              "t30": None if math.isnan(r["beats_to_30deg_mean"]) else r["beats_to_30deg_mean"],
              "reached": f"{r['reached_30deg']}/{r['episodes']}",
              "bottom": f"{r['top_reached']}/{r['episodes']}", "score": r.get("score"),
              "source": r.get("source")} for r in rows]
    bound = rows[0].get("ceiling", float("nan")) if rows else float("nan")
    if rows and rows[0]["env_id"] in LANDSCAPES:
        for c, r in zip(cells, rows):
            c["top"] = f"{r['top_reached']}/{r['episodes']}"
        h = rows[0].get("ceiling_ci95", float("nan"))
        cells.append({"policy": "ceiling (per-episode bound)", "return": f"{bound:.3f} [{bound - h:.3f}, {bound + h:.3f}]"})
        return tables.format_table(cells, [("policy", "policy", None), ("return", "return (95% CI)", None),
                                           ("score", "score", ".3f"), ("top", "top reached", None),
                                           ("source", "agent", None)])
    if math.isfinite(bound):
        cells.append({"policy": "ceiling (physics bound)", "return": f"{bound:.3f}"})
    return tables.format_table(cells, [("policy", "policy", None), ("return", "return (95% CI)", None),
                                       ("climb", "climb L/tau", ".4f"), ("efficiency", "efficiency", ".3f"),
                                       ("t30", "beats to 30deg", ".1f"), ("reached", "reached", None),
                                       ("bottom", "bottom reached", None), ("score", "score", ".3f"),
                                       ("source", "agent", None)])


def verdicts(rows: list[dict]) -> list[str]:
    """The issue's checks, in words: PPO against passive and the heuristics."""
    by = {r["policy"]: r for r in rows}
    out = []
    for algo, label in ALGO_LABELS.items():
        ppo = by.get(f"{algo} (seeds pooled)")
        if ppo is None:
            continue
        for name in REFERENCES:
            r = by.get(name)
            if r is None:
                continue
            overlap = not (ppo["return_lo"] > r["return_hi"] or r["return_lo"] > ppo["return_hi"])
            ratio = ppo["return_mean"] / r["return_mean"] if r["return_mean"] else float("nan")
            rel = "beats" if ppo["return_mean"] > r["return_mean"] else "is below"
            out.append(f"{label} (pooled) {rel} {name}: {ppo['return_mean']:.3f} vs {r['return_mean']:.3f} "
                       f"(ratio {ratio:.3f}); 95% intervals {'overlap' if overlap else 'do not overlap'}")
        seeds = [r for r in rows if r["policy"].startswith(f"{algo} seed")]
        if seeds and "passive" in by:
            every = all(s["return_lo"] > by["passive"]["return_hi"] for s in seeds)
            out.append(f"every {label} seed beats passive with non-overlapping intervals: {'yes' if every else 'no'}")
        bound = ppo.get("ceiling", float("nan"))
        if math.isfinite(bound):
            out.append(f"{label} (pooled) reaches {ppo['return_mean'] / bound:.3f} of the ceiling {bound:.3f}")
    return out




def check_against(reference: Path, path: Path) -> tuple[bool, str]:
    """Compare a table (and the episodes.csv beside it) with a reference table (and its own) with the
    tolerances that hold across machines (:mod:`baselines.reference`): (ok, every difference)."""
    from .reference import check_table

    result = check_table(Path(reference), Path(path), TABLE_FIELDS)
    with open(reference, newline="", encoding="utf-8") as fh:
        rows = sum(1 for _ in csv.DictReader(fh))
    return result.ok, result.message(Path(reference), rows)


# ------------------------------------------------------------------------------------------ models
def _seed_of(stem: str, algo: str) -> int | None:
    """k of the agent name ``seed<k>`` (ppo) or ``<algo>_seed<k>`` (:func:`baselines.train.agent_stem`)."""
    prefix = "seed" if algo == "ppo" else f"{algo}_seed"
    rest = stem[len(prefix):] if stem.startswith(prefix) else ""
    return int(rest) if rest.isdigit() else None


def ppo_models(env_id: str, mode: str, root: Path) -> list[tuple[str, Path, Path]]:
    """(name, model zip, learning-curve csv) of the trained agents of ``env_id``, algorithm by
    algorithm (:data:`ALGO_LABELS`), seed by seed: ``<algo> seed<k>``. Shipped: ``root/<env-id>/seed<k>.zip``
    (ppo), ``root/<env-id>/<algo>_seed<k>.zip``; runs: the run directories ``root/<env-id>/seed<k>``,
    ``root/<env-id>/<algo>_seed<k>`` that hold a ``model.zip``."""
    out = []
    folder = root / env_id
    for algo in ALGO_LABELS:
        found = []
        if mode == "shipped":
            for z in folder.glob("*.zip"):
                k = _seed_of(z.stem, algo)
                if k is not None:
                    found.append((k, z, z.with_suffix(".csv")))
        else:
            for d in folder.glob("*"):
                k = _seed_of(d.name, algo)
                if k is not None and (d / "model.zip").exists():
                    found.append((k, d / "model.zip", d / "progress.csv"))
        out += [(f"{algo} seed{k}", z, c) for k, z, c in sorted(found)]
    return out


def load_ppo(name: str, path: Path, trust_pickle: bool = False, env_id: str | None = None) -> P.SB3Agent:
    """A PPO model (shipped seed<k>.zip + .json, or a run directory's model.zip + model.json) with
    the config it was trained with (its wrapper stack), rebuilt without unpickling
    (:meth:`SB3Agent.load`; ``trust_pickle``: SB3's own loader, for zips without that metadata)."""
    return P.SB3Agent.load(path, name=name, trust_pickle=trust_pickle, env_id=env_id)


# ------------------------------------------------------------------------------------------- plots
def _field(env_id: str):
    import gymnasium as gym

    f = gym.make(env_id).unwrapped.scene.field
    return f.kind, f.alpha, f.floor


def plot_learning_curves(curves: dict[str, list[tuple[str, Path]]], refs: dict[str, dict[str, float]], path: Path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    envs = [e for e in curves if curves[e]]
    ncols = min(len(envs), 2) if len(envs) > 2 else max(1, len(envs))
    nrows = math.ceil(max(1, len(envs)) / ncols)
    fig, axes = plt.subplots(nrows, ncols, figsize=(6.0 * ncols, 4.2 * nrows), squeeze=False)
    for ax in axes.flat[len(envs):]:
        ax.set_visible(False)
    for ax, env_id in zip(axes.flat, envs):
        for (algo, label), color, fill in zip(ALGO_LABELS.items(), ("k", "C0", "C1"), ("0.6", "C0", "C1")):
            data = []
            for name, csv_path in curves[env_id]:
                if name.split(" ")[0] != algo or not csv_path.exists():
                    continue
                with open(csv_path, newline="") as fh:
                    rows = list(csv.DictReader(fh))
                if rows:
                    t = np.array([float(r["timesteps"]) for r in rows])
                    y = np.array([float(r["mean_return"]) for r in rows])
                    data.append((name, t, y))
                    ax.plot(t, y, lw=0.7, alpha=0.45, color=color)
            if data:
                grid = np.linspace(max(d[1][0] for d in data), min(d[1][-1] for d in data), 100)
                ys = np.array([np.interp(grid, t, y) for _, t, y in data])
                ax.plot(grid, ys.mean(axis=0), color=color, lw=2, label=f"{label} mean of {len(data)} seeds")
                ax.fill_between(grid, ys.min(axis=0), ys.max(axis=0), color=fill, alpha=0.3,
                                label=f"{label} min-max over seeds")
        for (label, value), ls in zip(refs.get(env_id, {}).items(), ("--", ":", "-.", (0, (5, 1)), (0, (1, 3)))):
            ax.axhline(value, ls=ls, color="C3" if label == "passive" else "C2", lw=1.2, label=f"{label} (evaluation)")
        ax.set_title(env_id)
        ax.set_xlabel("training beats (timesteps)")
        ax.set_ylabel("mean training episode return  ln(eta_end/eta_start)")
        ax.legend(fontsize=8, loc="lower right")
        ax.grid(alpha=0.3)
    fig.tight_layout()
    files.save_figure(fig, path, dpi=110)
    plt.close(fig)


def plot_trajectories(env_id: str, eps: list[Episodes], path: Path, n: int = SAMPLE_PATHS):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    kind, alpha, floor = _field(env_id)
    paths = {}
    lo, hi = np.array([np.inf, np.inf]), np.array([-np.inf, -np.inf])
    for ep in eps:
        k = min(n, ep.n)
        rot = math.pi / 2 - ep.direction[:k]          # rotate so that the gradient points along +y
        c, s = np.cos(rot)[:, None], np.sin(rot)[:, None]
        xy = ep.com[:k] - ep.com[:k, :1]
        xr = c * xy[..., 0] - s * xy[..., 1]
        yr = s * xy[..., 0] + c * xy[..., 1]
        paths[ep.policy] = (xr, yr)
        lo = np.minimum(lo, [np.nanmin(xr), np.nanmin(yr)])
        hi = np.maximum(hi, [np.nanmax(xr), np.nanmax(yr)])
    pad = 1.0
    lo, hi = lo - pad, hi + pad
    gx, gy = np.meshgrid(np.linspace(lo[0], hi[0], 200), np.linspace(lo[1], hi[1], 200))
    log_eta = alpha * gy if kind == "exponential" else np.log(np.maximum(floor, 1.0 + alpha * gy))
    cols = min(len(eps), 4)
    nrows = math.ceil(len(eps) / cols)
    fig, axes = plt.subplots(nrows, cols, figsize=(3.4 * cols + 1.0, 4.4 * nrows), squeeze=False,
                             sharex=True, sharey=True)
    for ax in axes.flat[len(eps):]:
        ax.set_visible(False)
    for ax, ep in zip(axes.flat, eps):
        im = ax.pcolormesh(gx, gy, log_eta, cmap="RdYlBu_r", shading="auto", vmin=-3.0, vmax=3.0)
        xr, yr = paths[ep.policy]
        for i in range(xr.shape[0]):
            ax.plot(xr[i], yr[i], lw=1.1)
            ax.plot(xr[i, 0], yr[i, 0], "k.", ms=4)
        ax.set_title(ep.policy, fontsize=10)
        ax.set_aspect("equal")
    for ax in axes[-1]:
        ax.set_xlabel("x' / L (across the gradient)")
    for ax in axes[:, 0]:
        ax.set_ylabel("y' / L (along the gradient)")
    fig.colorbar(im, ax=axes.ravel().tolist(), shrink=0.8, label="ln(eta / eta0)")
    fig.suptitle(f"{env_id}: first {n} evaluation episodes, gradient frame (start at the origin)", fontsize=10)
    files.save_figure(fig, path, dpi=110)
    plt.close(fig)


def plot_actions(env_id: str, eps: list[Episodes], path: Path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cols = min(len(eps), 4)
    nrows = math.ceil(len(eps) / cols)
    fig, axes = plt.subplots(nrows, cols, figsize=(3.4 * cols, 3.0 * nrows + 0.4), squeeze=False, sharey=True)
    for ax in axes.flat[len(eps):]:
        ax.set_visible(False)
    for ax, ep in zip(axes.flat, eps):
        ang = np.degrees(ep.angle_to_gradient()[:, :-1])      # the heading each action was taken at
        valid = np.arange(ep.action.shape[1])[None, :] < ep.length[:, None]
        ax.scatter(ang[valid], ep.action[valid], s=2, alpha=0.15, lw=0)
        ax.axhline(0, color="0.5", lw=0.6)
        ax.axvline(0, color="0.5", lw=0.6)
        ax.set_xlim(-180, 180)
        ax.set_xticks([-180, -90, 0, 90, 180])
        ax.set_ylim(-1.08, 1.08)
        ax.set_title(ep.policy, fontsize=10)
        ax.set_xlabel("heading - gradient direction (deg)")
    for ax in axes[:, 0]:
        ax.set_ylabel("action  (C0 L / c0_max)")
    fig.suptitle(f"{env_id}: action against the angle to the gradient (every beat of {eps[0].n} episodes)",
                 fontsize=10)
    fig.tight_layout()
    files.save_figure(fig, path, dpi=110)
    plt.close(fig)


# ---------------------------------------------------------------------------------------- compare
def compare_env(env_id: str, models: list[tuple[str, Path, Path]], episodes: int, seed: int, beats: int | None,
                log=print, trust_pickle: bool = False, source: str = "shipped") -> tuple[list[dict], list[Episodes],
                                                                                          list[dict]]:
    """The rows of ``env_id``: the hand-made policies (source "rule") and the trained ``models``
    (``source``: "shipped", "trained in this run" or "run directory"), with their normalised score."""
    v0 = passive_speed(env_id)
    bound, bound_ci = ceiling(env_id, v0, beats), float("nan")
    if env_id in LANDSCAPES:
        from .landscape import ceiling as landscape_ceiling

        bound, bound_ci = mean_ci(landscape_ceiling(env_id, episodes, seed, beats))
    eps: list[Episodes] = []
    for name in HAND_MADE[env_id]:
        eps.append(rollout(constant.for_env(env_id) if name == "constant" else P.make(name), env_id, episodes, seed,
                           beats))
        log(f"  {env_id} {name}: {eps[-1].wall_s:.1f} s")
    ppo_eps = []
    for name, path, _ in models:
        ppo_eps.append(rollout(load_ppo(name, path, trust_pickle, env_id), env_id, episodes, seed, beats))
        log(f"  {env_id} {name}: {ppo_eps[-1].wall_s:.1f} s")
    rows = [summarise(ep, v0, bound=bound, bound_ci=bound_ci) for ep in eps]
    for algo in ALGO_LABELS:
        runs = [ep for ep in ppo_eps if ep.policy.split(" ")[0] == algo]
        rows += [summarise(ep, v0, bound=bound, bound_ci=bound_ci) for ep in runs]
        if len(runs) > 1:
            pooled_ret = np.mean([ep.returns() for ep in runs], axis=0)
            pooled_climb = np.mean([ep.climb() for ep in runs], axis=0)
            row = summarise(runs[0], v0, pooled_ret, pooled_climb, name=f"{algo} (seeds pooled)", bound=bound,
                            bound_ci=bound_ci)
            row["top_reached"] = int(round(sum(top_reached(ep).sum() for ep in runs) / len(runs)))
            t30 = [ep.beats_to_heading() for ep in runs]
            reached = np.concatenate([t[np.isfinite(t)] for t in t30])
            row["beats_to_30deg_mean"] = float(reached.mean()) if reached.size else float("nan")
            row["reached_30deg"] = int(round(sum(np.isfinite(t).sum() for t in t30) / len(t30)))
            row["diverged"] = int(sum(ep.diverged.sum() for ep in runs))
            rows.append(row)
        elif len(runs) == 1:
            rows.append({**rows[-1], "policy": f"{algo} (seeds pooled)"})
    for r in rows:
        r["score"] = statistics.normalised(r["return_mean"], rows)
        r["source"] = "rule" if r["policy"] in HAND_MADE[env_id] else source
    if env_id in LANDSCAPES:      # no gradient direction: climb, efficiency and heading would be meaningless
        for r in rows:
            r.update(climb_mean=float("nan"), climb_ci95=float("nan"), efficiency=float("nan"),
                     beats_to_30deg_mean=float("nan"), reached_30deg=0)
    per_episode = []
    for ep in eps + ppo_eps:
        for i, (r, c) in enumerate(zip(ep.returns(), ep.climb())):
            per_episode.append({"env_id": env_id, "policy": ep.policy, "episode": i, "reset_seed": seed + i,
                                "return": float(r), "climb": float(c), "length": int(ep.length[i])})
    log(f"  passive speed v0 = {v0:.5f} L/tau (physics); passive episodes, first 10 beats: "
        f"{episode_speed(eps[0]):.5f} L/tau; " + (f"ceiling (per-episode ln(eta_max / eta_start) + 1, mean) = {bound:.4f} "
                                                  f"+- {bound_ci:.4f}" if env_id in LANDSCAPES else
                                                  f"ceiling (the straight climb at the fastest speed at each eta) = {bound:.4f}"))
    return rows, eps + ppo_eps, per_episode


def budget_algos(env_id: str) -> list[str]:
    """The algorithms ``--budget`` trains on ``env_id``: those whose hyperparameter file has a section
    for it (ppo_lstm only with sb3-contrib installed)."""
    import importlib.util

    from . import train as T

    out = []
    for algo in BUDGET_ALGOS:
        path = T.config_path(algo)
        if algo == "ppo_lstm" and importlib.util.find_spec("sb3_contrib") is None:
            continue
        if path.is_file() and env_id in T.read_sections(path):
            out.append(algo)
    return out


def run(mode: str, envs, episodes: int, seed: int, beats: int | None, out: Path, root: Path,
        train_seeds=BUDGET_SEEDS, progress: bool = True, reference: Path | None = None,
        trust_pickle: bool = False) -> int:
    """Evaluate, print and write the tables and plots; 1 if the table differs from the reference
    (``reference``, or with ``mode == "shipped"`` in the reference setting ``results/comparison.csv``)."""
    from .train import set_torch_threads

    set_torch_threads(1)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    timings = {}
    if mode == "budget":
        from . import train as T

        root = out / "runs"
        for env_id in envs:
            if env_id not in BUDGET_TRAINED:
                continue
            for algo in budget_algos(env_id):
                cfg = T.load_config(env_id, budget=True, algo=algo)
                t1 = time.perf_counter()
                for s in train_seeds:
                    meta = T.train(env_id, s, cfg, root / env_id / T.agent_stem(algo, s), progress=progress,
                                   fresh=True, command=f"python -m baselines.compare --budget ({algo} seed {s})")
                key = f"train {env_id}" + ("" if algo == "ppo" else f" {algo}")
                timings[key] = time.perf_counter() - t1
                print(f"trained {len(train_seeds)} {ALGO_LABELS[algo]} seed(s) on {env_id}: {cfg['n_timesteps']} "
                      f"beats each, {timings[key]:.0f} s ({meta['beats_per_s']:.0f} beats/s for the last seed)")
    all_rows, all_episodes, curves, refs = [], [], {}, {}
    for env_id in envs:
        trained_here = mode != "budget" or env_id in BUDGET_TRAINED
        models = ppo_models(env_id, mode, root) if trained_here else ppo_models(env_id, "shipped", SHIPPED_DIR)
        source = ("shipped" if not trained_here or mode == "shipped" else
                  "trained in this run" if mode == "budget" else "run directory")
        if not models:
            print(f"{env_id}: no PPO models under {root}", file=sys.stderr)
        t1 = time.perf_counter()
        rows, eps, per_episode = compare_env(env_id, models, episodes, seed, beats, trust_pickle=trust_pickle,
                                             source=source)
        timings[f"evaluate {env_id}"] = time.perf_counter() - t1
        all_rows += rows
        all_episodes += per_episode
        curves[env_id] = [(name, c) for name, _, c in models]
        refs[env_id] = {r["policy"]: r["return_mean"] for r in rows if r["policy"] in REFERENCES}
        print(f"\n{env_id}: {episodes} episodes (reset seeds {seed}..{seed + episodes - 1}), "
              f"{rows[0]['beats']} beats each; v0 = {rows[0]['passive_speed']:.5f} L/tau")
        print(format_table(rows))
        for line in verdicts(rows):
            print("  " + line)
        plot_trajectories(env_id, eps, out / f"trajectories_{env_id}.png")
        plot_actions(env_id, eps, out / f"actions_{env_id}.png")
    write_csv(out / "comparison.csv", all_rows, TABLE_FIELDS)
    write_csv(out / "episodes.csv", all_episodes, ("env_id", "policy", "episode", "reset_seed", "return", "climb", "length"))
    if any(curves.values()):
        plot_learning_curves(curves, refs, out / "learning_curves.png")
    t1 = time.perf_counter()
    aggregate = statistics.estimates(all_rows)
    statistics.write(aggregate, out / "aggregate.csv")
    statistics.plot(aggregate, out / "aggregate.png")
    timings["statistics"] = time.perf_counter() - t1
    print("\n" + statistics.table(aggregate))
    total = time.perf_counter() - t0
    print("\nwall time: " + ", ".join(f"{k} {v:.0f} s" for k, v in timings.items()) + f"; total {total:.0f} s")
    print(f"wrote {out}/comparison.csv, episodes.csv, aggregate.csv and the PNG plots")
    status = 0
    if reference is not None:
        ok, msg = check_against(Path(reference), out / "comparison.csv")
        print(("OK: " if ok else "MISMATCH:\n") + msg)
        status = 0 if ok else 1
    elif mode == "shipped" and (RESULTS_DIR / "comparison.csv").exists() and out.resolve() != RESULTS_DIR.resolve():
        if episodes == 100 and seed == EVAL_SEED and beats is None and set(envs) == set(ENVS):
            ok, msg = check_against(RESULTS_DIR / "comparison.csv", out / "comparison.csv")
            print(("OK: " if ok else "MISMATCH:\n") + msg)
            agg_ok, diffs = statistics.check(RESULTS_DIR / "aggregate.csv", aggregate)
            print((f"OK: aggregate.csv agrees with {RESULTS_DIR / 'aggregate.csv'} within "
                   f"{statistics.ABS_TOLERANCE:g}") if agg_ok else
                  "MISMATCH of aggregate.csv:\n" + "\n".join("  " + d for d in diffs))
            status = 0 if ok and agg_ok else 1
        else:
            print("(not the reference setting: 100 episodes, default seed and beats, every env; no check)")
    return status


def main(argv=None) -> int:
    from viscogym.utils.paths import OutputPathError, output_folder
    from viscogym.utils.shell import os_error_line

    from .cli import OneLineParser

    ap = OneLineParser(prog="python -m baselines.compare", description=__doc__.split("\n\n")[0])
    mode = ap.add_mutually_exclusive_group()
    mode.add_argument("--shipped", action="store_true", help="the shipped agents of baselines/trained (default)")
    mode.add_argument("--budget", action="store_true", help="train PPO from scratch (budget) first")
    mode.add_argument("--runs", metavar="DIR", help="the models of DIR/<env-id>/seed<k>/model.zip")
    ap.add_argument("--env", action="append", choices=ENVS, help="environment(s) (default all)")
    ap.add_argument("--episodes", type=int, default=100)
    ap.add_argument("--seed", type=int, default=EVAL_SEED, help="reset seed of the first episode")
    ap.add_argument("--beats", type=int, help="episode length (default: the env's, 200)")
    ap.add_argument("--train-seeds", type=int, nargs="+", default=None,
                    help=f"--budget: PPO seeds (default {' '.join(map(str, BUDGET_SEEDS))})")
    ap.add_argument("--out", help="output directory (default out/compare-<mode>)")
    ap.add_argument("--reference", metavar="CSV", help="check the table against this one, field by field "
                                                        "(default with --shipped in the reference setting: "
                                                        "baselines/results/comparison.csv)")
    ap.add_argument("--trust-pickle", action="store_true", help="load model zips without baselines.train's "
                    "metadata through stable-baselines3's loader, which unpickles them: code in a crafted "
                    "file runs (only for files you trust)")
    ap.add_argument("--no-progress", action="store_true")
    args = ap.parse_args(argv)
    if not 1 <= args.episodes <= MAX_EPISODES:
        ap.error(f"--episodes {args.episodes}: expected a whole number from 1 to {MAX_EPISODES}")
    if args.beats is not None and not 1 <= args.beats <= MAX_BEATS:
        ap.error(f"--beats {args.beats}: expected a whole number from 1 to {MAX_BEATS}")
    if not 0 <= args.seed < 2 ** 32:
        ap.error(f"--seed {args.seed}: expected a whole number from 0 to {2 ** 32 - 1}")
    if args.train_seeds is not None and not args.budget:
        ap.error("--train-seeds: only with --budget (the seeds PPO is trained with)")
    bad = [k for k in args.train_seeds or () if not 0 <= k < 2 ** 32]
    if bad:
        ap.error(f"--train-seeds {bad[0]}: expected whole numbers from 0 to {2 ** 32 - 1}")
    if args.runs and not Path(args.runs).is_dir():
        ap.error(f"--runs {args.runs}: no such folder; expected the parent of <env-id>/seed<k> run directories")
    kind = "budget" if args.budget else "runs" if args.runs else "shipped"
    root = Path(args.runs) if args.runs else SHIPPED_DIR
    out = Path(args.out) if args.out else Path("out") / f"compare-{kind}"
    try:
        if args.reference:          # readable UTF-8 CSV with the table's columns, before any work
            header = files.read_text(args.reference, "--reference").split("\n", 1)[0]
            if not header.startswith("env_id,policy,"):
                ap.error(f"--reference {args.reference}: not a comparison table (its header: {header[:60]!r})")
        output_folder(out)
    except (files.UserFileError, OutputPathError) as exc:
        ap.error(str(exc))
    try:
        envs = list(dict.fromkeys(args.env)) if args.env else list(ENVS)     # each task once, in the order given
        return run(kind, envs, args.episodes, args.seed, args.beats, out, root,
                   tuple(args.train_seeds or BUDGET_SEEDS), progress=not args.no_progress, reference=args.reference,
                   trust_pickle=args.trust_pickle)
    except OSError as exc:                     # a full disk, standard output: one line naming the file
        print(f"{ap.prog}: error: {os_error_line(exc)}", file=sys.stderr)
        return 2
    except ValueError as exc:                  # an agent's file
        print(f"{ap.prog}: error: {(str(exc).splitlines() or [type(exc).__name__])[0]}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    from .cli import exit_with, run_command

    exit_with(run_command("python -m baselines.compare", main))
