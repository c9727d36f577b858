"""Transfer between the two models: PPO trained on the orientation model (``model="spp"``) and on the
bead chain, each evaluated on both, on the same seeded episodes.

    python -m baselines.transfer [--env Viscotaxis-v0] [--seeds 0 1 2] [--episodes 100] [--out DIR]

The SPP's agents are trained here with the env's section of ``hyperparams/ppo.yml`` and
``env_kwargs: {model: spp}`` into ``runs/transfer/<env-id>/spp_seed<k>`` (resumable, as every run of
:mod:`baselines.train`); the chain's are the shipped ones (``baselines/trained/<env-id>/seed<k>``,
the same section on the chain), or with ``--retrain-chain`` trained here as well, so that both
training times are measured in one run. Every agent is then evaluated on both models, 100 episodes from
EVAL_SEED. Rows go to ``DIR/transfer-<env-id>.csv`` as they come (an interruption keeps what is done); the
table prints at the end, with each agent's training beats and wall time.
"""
from __future__ import annotations

import csv
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

from baselines.compare import load_ppo
from baselines.evaluation import EVAL_SEED, mean_ci, rollout
from baselines.train import RUNS_DIR, load_config, train
from viscogym.utils.shell import OneLineParser

MODELS = ("spp", "bead-chain")
FIELDS = ("trained_on", "seed", "evaluated_on", "mean", "ci95", "episodes", "train_beats", "train_wall_s",
          "eval_wall_s", "load_average")


def trained_agent(env_id: str, model: str, seed: int, progress: bool, timesteps: int | None = None) -> Path:
    """Train (or find) the agent of ``seed`` on ``model`` (the section's n_timesteps, or ``timesteps``);
    returns its run directory."""
    overrides = [f"env_kwargs={{model: {model}}}"] + ([f"n_timesteps={timesteps}"] if timesteps else [])
    cfg = load_config(env_id, None, False, overrides)
    run_dir = RUNS_DIR / "transfer" / env_id / (f"{model}_seed{seed}" + (f"_{timesteps}" if timesteps else ""))
    train(env_id, seed, cfg, run_dir, progress=progress,
          command=f"python -m baselines.transfer --env {env_id} --seeds {seed}")
    return run_dir


def agents(env_id: str, seeds, progress: bool, retrain_chain: bool, timesteps: int | None = None):
    """(trained_on, seed, model zip, training metadata) of every agent of the comparison."""
    shipped = Path(__file__).resolve().parent / "trained" / env_id
    for model in MODELS:
        for seed in seeds:
            if model == "bead-chain" and not retrain_chain:
                zip_path = shipped / f"seed{seed}.zip"
                yield model, seed, zip_path, json.loads(zip_path.with_suffix(".json").read_text())
                continue
            run_dir = trained_agent(env_id, model, seed, progress, timesteps)
            yield model, seed, run_dir / "model.zip", json.loads((run_dir / "model.json").read_text())


def run(env_id: str, seeds, episodes: int, out: Path, progress: bool = True, retrain_chain: bool = False,
        timesteps: int | None = None) -> list[dict]:
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"transfer-{env_id}.csv"
    rows = []
    with path.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=FIELDS)
        writer.writeheader()
        for trained_on, seed, zip_path, meta in agents(env_id, seeds, progress, retrain_chain, timesteps):
            agent = load_ppo(f"ppo {trained_on} seed{seed}", zip_path)
            for evaluated_on in MODELS:
                t0 = time.perf_counter()
                ep = rollout(agent, env_id, episodes=episodes, seed=EVAL_SEED, model=evaluated_on)
                mean, ci = mean_ci(ep.returns())
                row = {"trained_on": trained_on, "seed": seed, "evaluated_on": evaluated_on, "mean": mean,
                       "ci95": ci, "episodes": episodes, "train_beats": int(meta["timesteps"]),
                       "train_wall_s": float(meta["wall_s"]), "eval_wall_s": time.perf_counter() - t0,
                       "load_average": round(os.getloadavg()[0], 2)}
                rows.append(row)
                writer.writerow(row)
                f.flush()
                print(f"ppo trained on {trained_on:10s} seed {seed}, evaluated on {evaluated_on:10s}: "
                      f"{mean:.3f} +- {ci:.3f}", flush=True)
    return rows


def table(rows: list[dict]) -> str:
    """Per (trained on, evaluated on): the mean return over the seeds' agents (each +- its 95 %
    interval), and the training beats and wall seconds per agent."""
    lines = ["| trained on | evaluated on | return per seed (100 episodes, 95 % CI) | mean of seeds | "
             "training beats | training wall s |", "|---|---|---|---|---|---|"]
    for trained_on in MODELS:
        for evaluated_on in MODELS:
            sel = [r for r in rows if r["trained_on"] == trained_on and r["evaluated_on"] == evaluated_on]
            if not sel:
                continue
            per_seed = ", ".join(f"{r['mean']:.3f} +- {r['ci95']:.3f}" for r in sel)
            walls = ", ".join(f"{r['train_wall_s']:.0f}" for r in sel)
            lines.append(f"| {trained_on} | {evaluated_on} | {per_seed} | {np.mean([r['mean'] for r in sel]):.3f} | "
                         f"{sel[0]['train_beats']} | {walls} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = OneLineParser(prog="python -m baselines.transfer", description=__doc__.split("\n\n")[0])
    ap.add_argument("--env", default="Viscotaxis-v0", help="environment id (default Viscotaxis-v0)")
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2], help="agent seeds (default 0 1 2)")
    ap.add_argument("--episodes", type=int, default=100, help="seeded evaluation episodes (default 100)")
    ap.add_argument("--out", default="baselines/results", help="folder of transfer-<env-id>.csv (default baselines/results)")
    ap.add_argument("--retrain-chain", action="store_true",
                    help="train the chain's agents here too (runs/transfer/<env-id>/bead-chain_seed<k>), so that "
                         "both training times come from one run, instead of evaluating the shipped ones")
    ap.add_argument("--timesteps", type=int, help="training beats per agent (default: the section's n_timesteps)")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar while training")
    args = ap.parse_args(argv)
    if not 2 <= args.episodes <= 10_000:
        ap.error(f"--episodes = {args.episodes}: allowed 2 .. 10000")
    try:
        rows = run(args.env, args.seeds, args.episodes, Path(args.out), progress=not args.no_progress,
                   retrain_chain=args.retrain_chain, timesteps=args.timesteps)
    except KeyboardInterrupt:
        print("interrupted: the rows so far are in transfer-<env-id>.csv; the same command resumes training",
              file=sys.stderr)
        return 130
    print(table(rows))
    return 0


if __name__ == "__main__":
    from .cli import exit_with, run_command

    exit_with(run_command("python -m baselines.transfer", main))
