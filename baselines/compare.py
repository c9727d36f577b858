"""Compare every policy on the same seeded episodes: tables (stdout, CSV) and plots (PNG).

    python -m baselines.compare --budget     # train PPO from scratch (small budget), then compare
    python -m baselines.compare --shipped    # the shipped agents (baselines/trained/): reproduces
                                             # baselines/results/comparison.csv bit for bit
    python -m baselines.compare --runs runs  # the models of python -m baselines.train (runs/<env-id>/seed<k>)

Per environment, every policy runs the same ``--episodes`` (100) episodes: one native vector env
reset with seed 1000000, so episode i has reset seed 1000000 + i for every policy. Policies:
passive (action 0), the +y steering heuristic (Viscotaxis-v0), the sensing heuristic (both envs),
the oracle steering (ViscotaxisRandomGradient-v0 only: privileged, it reads the true gradient
direction from info) and every PPO seed (deterministic actions), plus a pooled PPO row (the
per-episode mean over the seeds). The hand-made policies act on the native vector env; a PPO seed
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

With ``--shipped`` in the reference setting (100 episodes, the default seed and beats, both envs)
the table is checked field by field against ``baselines/results/comparison.csv`` (found next to
this module); ``--reference FILE`` checks against FILE instead, in any setting. The exit status is
1 on any difference.

Outputs in ``--out``: ``comparison.csv`` (one row per env and policy, floats as repr, exact),
``episodes.csv`` (per-episode return and climb), ``learning_curves.png``, ``trajectories_<env>.png``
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

from viscogym.utils import tables

from . import policies as P
from .evaluation import EVAL_SEED, Episodes, mean_ci, rollout

ENVS = ("Viscotaxis-v0", "ViscotaxisRandomGradient-v0")
HAND_MADE = {"Viscotaxis-v0": ("passive", "heuristic", "sensing"),
             "ViscotaxisRandomGradient-v0": ("passive", "sensing", "oracle")}
SHIPPED_DIR = Path(__file__).parent / "trained"
"""The shipped agents, ``<env-id>/seed<k>.{zip,json,csv}`` (package data)."""
RESULTS_DIR = Path(__file__).parent / "results"
"""The reference table ``comparison.csv``, ``episodes.csv`` and the plots (package data)."""
BUDGET_SEEDS = (0, 1)
TABLE_FIELDS = ("env_id", "policy", "episodes", "beats", "return_mean", "return_ci95", "return_lo", "return_hi",
                "climb_mean", "climb_ci95", "efficiency", "beats_to_30deg_mean", "reached_30deg", "diverged",
                "passive_speed")
SAMPLE_PATHS = 8


# ---------------------------------------------------------------------------------------- metrics
def passive_speed(env_id: str) -> float:
    """Passive swimming speed at eta0 of the env's swimmer (uniform field, C0 = 0), L / tau."""
    import gymnasium as gym

    from viscogym.analysis.measure import measure

    scene = gym.make(env_id).unwrapped.scene
    scene = scene.with_overrides({"field.kind": "uniform", "field.alpha": 0.0, "flagellum.c0": 0.0,
                                  "run.beats": 12, "run.transient": 2})
    return float(measure(scene)["speed"])


def episode_speed(ep: Episodes, beats: int = 10) -> float:
    """Mean centre-of-mass displacement per beat over the first ``beats`` beats (eta ~ eta0 there)."""
    k = min(beats, int(ep.length.min()))
    step = np.linalg.norm(np.diff(ep.com[:, :k + 1], axis=1), axis=-1)
    return float(step.mean())


def summarise(ep: Episodes, v0: float, returns=None, climb=None, name=None) -> dict:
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
            "reached_30deg": int(reached.sum()), "diverged": int(ep.diverged.sum()), "passive_speed": v0}


# ------------------------------------------------------------------------------------------ tables
def format_table(rows: list[dict]) -> str:
    """The comparison as an aligned table (:func:`viscogym.utils.tables.format_table`)."""
    cells = [{"policy": r["policy"], "return": f"{r['return_mean']:.3f} [{r['return_lo']:.3f}, {r['return_hi']:.3f}]",
              "climb": r["climb_mean"], "efficiency": r["efficiency"],
              "t30": None if math.isnan(r["beats_to_30deg_mean"]) else r["beats_to_30deg_mean"],
              "reached": f"{r['reached_30deg']}/{r['episodes']}"} for r in rows]
    return tables.format_table(cells, [("policy", "policy", None), ("return", "return (95% CI)", None),
                                       ("climb", "climb L/tau", ".4f"), ("efficiency", "efficiency", ".3f"),
                                       ("t30", "beats to 30deg", ".1f"), ("reached", "reached", None)])


def verdicts(rows: list[dict]) -> list[str]:
    """The issue's checks, in words: PPO against passive and the heuristics."""
    by = {r["policy"]: r for r in rows}
    out = []
    ppo = by.get("ppo (seeds pooled)")
    if ppo is None:
        return out
    for name in ("passive", "heuristic", "sensing", "oracle"):
        r = by.get(name)
        if r is None:
            continue
        overlap = not (ppo["return_lo"] > r["return_hi"] or r["return_lo"] > ppo["return_hi"])
        ratio = ppo["return_mean"] / r["return_mean"] if r["return_mean"] else float("nan")
        rel = "beats" if ppo["return_mean"] > r["return_mean"] else "is below"
        out.append(f"PPO (pooled) {rel} {name}: {ppo['return_mean']:.3f} vs {r['return_mean']:.3f} "
                   f"(ratio {ratio:.3f}); 95% intervals {'overlap' if overlap else 'do not overlap'}")
    seeds = [r for r in rows if r["policy"].startswith("ppo seed")]
    if seeds and "passive" in by:
        every = all(s["return_lo"] > by["passive"]["return_hi"] for s in seeds)
        out.append(f"every PPO seed beats passive with non-overlapping intervals: {'yes' if every else 'no'}")
    return out


def write_csv(path: Path, rows: list[dict], fields) -> None:
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=fields)
        w.writeheader()
        for r in rows:
            w.writerow({k: (repr(float(v)) if isinstance(v, (float, np.floating)) else v) for k, v in r.items()})


def check_against(reference: Path, path: Path, episodes_path: Path | None = None) -> tuple[bool, str]:
    """Compare a table with a reference table, field by field, exactly (floats as their repr)."""
    def rows(p):
        with open(p, newline="") as fh:
            return {(r["env_id"], r["policy"]): r for r in csv.DictReader(fh)}
    ref, new = rows(reference), rows(path)
    diffs = [f"{key}: not in the reference" for key in new if key not in ref]
    for key, r in ref.items():
        if key not in new:
            diffs.append(f"{key}: missing")
            continue
        for f in TABLE_FIELDS:
            if r.get(f) != new[key].get(f):
                diffs.append(f"{key} {f}: {new[key].get(f)} != {r.get(f)} (reference)")
    if diffs:
        return False, "\n".join(diffs[:20])
    return True, f"every number of {reference} reproduced bit for bit ({len(ref)} rows)"


# ------------------------------------------------------------------------------------------ models
def ppo_models(env_id: str, mode: str, root: Path) -> list[tuple[str, Path, Path]]:
    """(name, model zip, learning-curve csv) of the PPO seeds of ``env_id``."""
    out = []
    if mode == "shipped":
        for z in sorted((root / env_id).glob("seed*.zip"), key=lambda p: int(p.stem[4:])):
            out.append((f"ppo {z.stem}", z, z.with_suffix(".csv")))
    else:
        for d in sorted((root / env_id).glob("seed*"), key=lambda p: int(p.name[4:])):
            if (d / "model.zip").exists():
                out.append((f"ppo {d.name}", d / "model.zip", d / "progress.csv"))
    return out


def load_ppo(name: str, path: Path, trust_pickle: bool = False) -> P.SB3Agent:
    """A PPO model (shipped seed<k>.zip + .json, or a run directory's model.zip + model.json) with
    the config it was trained with (its wrapper stack), rebuilt without unpickling
    (:meth:`SB3Agent.load`; ``trust_pickle``: SB3's own loader, for zips without that metadata)."""
    return P.SB3Agent.load(path, name=name, trust_pickle=trust_pickle)


# ------------------------------------------------------------------------------------------- plots
def _field(env_id: str):
    import gymnasium as gym

    f = gym.make(env_id).unwrapped.scene.field
    return f.alpha, f.floor


def plot_learning_curves(curves: dict[str, list[tuple[str, Path]]], refs: dict[str, dict[str, float]], path: Path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    envs = [e for e in curves if curves[e]]
    fig, axes = plt.subplots(1, max(1, len(envs)), figsize=(6.0 * max(1, len(envs)), 4.2), squeeze=False)
    for ax, env_id in zip(axes[0], envs):
        data = []
        for name, csv_path in curves[env_id]:
            if not csv_path.exists():
                continue
            with open(csv_path, newline="") as fh:
                rows = list(csv.DictReader(fh))
            if rows:
                t = np.array([float(r["timesteps"]) for r in rows])
                y = np.array([float(r["mean_return"]) for r in rows])
                data.append((name, t, y))
                ax.plot(t, y, lw=0.7, alpha=0.45)
        if data:
            grid = np.linspace(max(d[1][0] for d in data), min(d[1][-1] for d in data), 100)
            ys = np.array([np.interp(grid, t, y) for _, t, y in data])
            ax.plot(grid, ys.mean(axis=0), color="k", lw=2, label=f"PPO mean of {len(data)} seeds")
            ax.fill_between(grid, ys.min(axis=0), ys.max(axis=0), color="0.6", alpha=0.35, label="min-max over seeds")
        for (label, value), ls in zip(refs.get(env_id, {}).items(), ("--", ":", "-.", (0, (5, 1)))):
            ax.axhline(value, ls=ls, color="C3" if label == "passive" else "C2", lw=1.2, label=f"{label} (evaluation)")
        ax.set_title(env_id)
        ax.set_xlabel("training beats (timesteps)")
        ax.set_ylabel("mean training episode return  ln(eta_end/eta_start)")
        ax.legend(fontsize=8, loc="lower right")
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_trajectories(env_id: str, eps: list[Episodes], path: Path, n: int = SAMPLE_PATHS):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    alpha, floor = _field(env_id)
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
    log_eta = np.log(np.maximum(floor, 1.0 + alpha * gy))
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
    fig.savefig(path, dpi=110)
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
    fig.savefig(path, dpi=110)
    plt.close(fig)


# ---------------------------------------------------------------------------------------- compare
def compare_env(env_id: str, models: list[tuple[str, Path, Path]], episodes: int, seed: int, beats: int | None,
                log=print, trust_pickle: bool = False) -> tuple[list[dict], list[Episodes], list[dict]]:
    v0 = passive_speed(env_id)
    eps: list[Episodes] = []
    for name in HAND_MADE[env_id]:
        eps.append(rollout(P.make(name), env_id, episodes, seed, beats))
        log(f"  {env_id} {name}: {eps[-1].wall_s:.1f} s")
    ppo_eps = []
    for name, path, _ in models:
        ppo_eps.append(rollout(load_ppo(name, path, trust_pickle), env_id, episodes, seed, beats))
        log(f"  {env_id} {name}: {ppo_eps[-1].wall_s:.1f} s")
    rows = [summarise(ep, v0) for ep in eps + ppo_eps]
    if len(ppo_eps) > 1:
        pooled_ret = np.mean([ep.returns() for ep in ppo_eps], axis=0)
        pooled_climb = np.mean([ep.climb() for ep in ppo_eps], axis=0)
        row = summarise(ppo_eps[0], v0, pooled_ret, pooled_climb, name="ppo (seeds pooled)")
        t30 = [ep.beats_to_heading() for ep in ppo_eps]
        reached = np.concatenate([t[np.isfinite(t)] for t in t30])
        row["beats_to_30deg_mean"] = float(reached.mean()) if reached.size else float("nan")
        row["reached_30deg"] = int(round(sum(np.isfinite(t).sum() for t in t30) / len(t30)))
        row["diverged"] = int(sum(ep.diverged.sum() for ep in ppo_eps))
        rows.append(row)
    elif len(ppo_eps) == 1:
        rows.append({**rows[-1], "policy": "ppo (seeds pooled)"})
    per_episode = []
    for ep in eps + ppo_eps:
        for i, (r, c) in enumerate(zip(ep.returns(), ep.climb())):
            per_episode.append({"env_id": env_id, "policy": ep.policy, "episode": i, "reset_seed": seed + i,
                                "return": float(r), "climb": float(c), "length": int(ep.length[i])})
    log(f"  passive speed v0 = {v0:.5f} L/tau (physics); passive episodes, first 10 beats: "
        f"{episode_speed(eps[0]):.5f} L/tau")
    return rows, eps + ppo_eps, per_episode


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
            cfg = T.load_config(env_id, budget=True)
            t1 = time.perf_counter()
            for s in train_seeds:
                meta = T.train(env_id, s, cfg, root / env_id / f"seed{s}", progress=progress, fresh=True,
                               command=f"python -m baselines.compare --budget (seed {s})")
            timings[f"train {env_id}"] = time.perf_counter() - t1
            print(f"trained {len(train_seeds)} PPO seed(s) on {env_id}: {cfg['n_timesteps']} beats each, "
                  f"{timings[f'train {env_id}']:.0f} s ({meta['beats_per_s']:.0f} beats/s for the last seed)")
    all_rows, all_episodes, curves, refs = [], [], {}, {}
    for env_id in envs:
        models = ppo_models(env_id, mode, root)
        if not models:
            print(f"{env_id}: no PPO models under {root}", file=sys.stderr)
        t1 = time.perf_counter()
        rows, eps, per_episode = compare_env(env_id, models, episodes, seed, beats, trust_pickle=trust_pickle)
        timings[f"evaluate {env_id}"] = time.perf_counter() - t1
        all_rows += rows
        all_episodes += per_episode
        curves[env_id] = [(name, c) for name, _, c in models]
        refs[env_id] = {r["policy"]: r["return_mean"] for r in rows if r["policy"] in ("passive", "heuristic", "sensing", "oracle")}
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
    total = time.perf_counter() - t0
    print("\nwall time: " + ", ".join(f"{k} {v:.0f} s" for k, v in timings.items()) + f"; total {total:.0f} s")
    print(f"wrote {out}/comparison.csv, episodes.csv and the PNG plots")
    status = 0
    if reference is not None:
        ok, msg = check_against(Path(reference), out / "comparison.csv")
        print(("OK: " if ok else "MISMATCH:\n") + msg)
        status = 0 if ok else 1
    elif mode == "shipped" and (RESULTS_DIR / "comparison.csv").exists() and out.resolve() != RESULTS_DIR.resolve():
        if episodes == 100 and seed == EVAL_SEED and beats is None and set(envs) == set(ENVS):
            ok, msg = check_against(RESULTS_DIR / "comparison.csv", out / "comparison.csv")
            print(("OK: " if ok else "MISMATCH:\n") + msg)
            status = 0 if ok else 1
        else:
            print("(not the reference setting: 100 episodes, default seed and beats, both envs; no check)")
    return status


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m baselines.compare", description=__doc__.split("\n\n")[0])
    mode = ap.add_mutually_exclusive_group()
    mode.add_argument("--shipped", action="store_true", help="the shipped agents of baselines/trained (default)")
    mode.add_argument("--budget", action="store_true", help="train PPO from scratch (budget) first")
    mode.add_argument("--runs", metavar="DIR", help="the models of DIR/<env-id>/seed<k>/model.zip")
    ap.add_argument("--env", action="append", choices=ENVS, help="environment(s) (default both)")
    ap.add_argument("--episodes", type=int, default=100)
    ap.add_argument("--seed", type=int, default=EVAL_SEED, help="reset seed of the first episode")
    ap.add_argument("--beats", type=int, help="episode length (default: the env's, 200)")
    ap.add_argument("--train-seeds", type=int, nargs="+", default=list(BUDGET_SEEDS), help="--budget: PPO seeds")
    ap.add_argument("--out", help="output directory (default out/compare-<mode>)")
    ap.add_argument("--reference", metavar="CSV", help="check the table against this one, field by field "
                                                        "(default with --shipped in the reference setting: "
                                                        "baselines/results/comparison.csv)")
    ap.add_argument("--trust-pickle", action="store_true", help="load model zips without baselines.train's "
                    "metadata through stable-baselines3's loader, which unpickles them: code in a crafted "
                    "file runs (only for files you trust)")
    ap.add_argument("--no-progress", action="store_true")
    args = ap.parse_args(argv)
    kind = "budget" if args.budget else "runs" if args.runs else "shipped"
    root = Path(args.runs) if args.runs else SHIPPED_DIR
    out = Path(args.out) if args.out else Path("out") / f"compare-{kind}"
    return run(kind, args.env or list(ENVS), args.episodes, args.seed, args.beats, out, root,
               tuple(args.train_seeds), progress=not args.no_progress, reference=args.reference,
               trust_pickle=args.trust_pickle)


if __name__ == "__main__":
    sys.exit(main())
