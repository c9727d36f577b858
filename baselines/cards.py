"""Agent cards: a README.md in each folder of shipped agents, made from what training and evaluation recorded.

    python -m baselines.cards                  # every baselines/trained/<env-id>/README.md
    python -m baselines.cards --videos         # ... and a replay video <agent>.mp4 beside each agent

A card states, per agent of the folder: the algorithm, the training beats, wall time and throughput
(from the agent's ``.json``, written by ``baselines.train``), the evaluation return with its 95 %
interval on the 100 seeded episodes of ``baselines/results/comparison.csv``, the hyperparameters,
the versions it was trained with, and the commands to reproduce and to replay it. Nothing on a
card is typed by hand: rerun this command after training or evaluating again.
"""
from __future__ import annotations

import argparse
import csv
import json
import sys
from pathlib import Path

import yaml

HERE = Path(__file__).parent
TRAINED = HERE / "trained"
RESULTS = HERE / "results" / "comparison.csv"
ALGO_NAMES = {"ppo": "PPO (stable-baselines3)", "ppo_lstm": "RecurrentPPO (sb3-contrib, LSTM policy)",
              "sac": "SAC (stable-baselines3)"}


def _agents(folder: Path) -> list[tuple[str, str, dict]]:
    """(file stem, row name in the comparison, training metadata) of each shipped agent in
    ``folder``, found and named as :func:`baselines.compare.ppo_models` finds and names them."""
    from baselines.compare import ppo_models

    return [(z.stem, name, json.loads(z.with_suffix(".json").read_text()))
            for name, z, _ in ppo_models(folder.name, "shipped", folder.parent) if z.with_suffix(".json").exists()]


def _results(path: Path) -> dict[tuple[str, str], dict]:
    if not path.exists():
        return {}
    with open(path, newline="") as fh:
        return {(row["env_id"], row["policy"]): row for row in csv.DictReader(fh)}


def _curve(path: Path) -> list[dict]:
    if not path.exists():
        return []
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def _rows(path: Path) -> int:
    return len(_curve(path))


def _stopped_by(path: Path, meta: dict) -> str:
    """"plateau" (the stop rule ended the run), else "budget" and whether the curve meets the
    default rule at its end (:mod:`baselines.stopping`)."""
    from baselines.stopping import DEFAULTS, plateaued

    if meta.get("stopped_by") == "plateau":
        return "plateau"
    return "budget (curve " + ("meets" if plateaued(_curve(path), DEFAULTS) else "does not meet") + " the rule)"


def card(env_id: str, folder: Path, results: dict) -> str:
    """The README.md text of the agents in ``folder``."""
    agents = _agents(folder)
    lines = [f"# Trained agents for `{env_id}`", "",
             f"{len(agents)} agent(s), each a stable-baselines3 zip (`<agent>.zip`, only its tensors are read "
             "when loaded by this project) with `<agent>.json` (how it was trained) and `<agent>.csv` "
             "(its learning curve). Evaluation: deterministic actions on the 100 seeded episodes of "
             "`python -m baselines.compare --shipped` (reset seeds 1000000..1000099), mean episode return "
             "with its 95 % interval (Student's t).", "",
             "| agent | algorithm | training beats | stopped by | curve rows | wall time | beats/s | machine | load "
             "(start, end) | return (95 % CI) | score | video |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for stem, name, meta in agents:
        cfg = meta.get("config", {})
        algo = cfg.get("algo", "ppo")
        row = results.get((env_id, name))
        ret = (f"{float(row['return_mean']):.3f} +- {float(row['return_ci95']):.3f}" if row else "not evaluated")
        video = f"[{stem}.mp4]({stem}.mp4)" if (folder / f"{stem}.mp4").exists() else "-"
        v = meta.get("versions", {})
        machine = f"{v.get('cpu_count', '?')} cores, numba threads {meta.get('numba_threads', '?')}"
        load = meta.get("load_average")
        load = f"{load[0]:.2f}, {load[1]:.2f}" if load else "not recorded"
        score = f"{float(row['score']):.3f}" if row and row.get("score") else "-"
        lines.append(f"| `{stem}` | {ALGO_NAMES.get(algo, algo)} | {int(meta.get('timesteps', 0)):,} | "
                     f"{_stopped_by(folder / f'{stem}.csv', meta)} | {_rows(folder / f'{stem}.csv')} | "
                     f"{float(meta.get('wall_s', 0)):.0f} s | {float(meta.get('beats_per_s', 0)):.0f} | {machine} | "
                     f"{load} | {ret} | {score} | {video} |")
    lines += ["", "Stopped by: *plateau* when the trainer's stop rule (`stop` in the section: the mean training "
              "return of the last 10 % of the timesteps within 1 % of the 10 % before, at least 10 curve rows in "
              "each) ended the run; *budget* when `n_timesteps` did, with whether the curve meets the rule at its "
              "end. Load: `uptime`'s 1-minute load average at the start and the end of the training (2 cores; "
              "above about 1 another process shared the machine and the wall time is an upper bound). Score: "
              "(return - passive) / (ceiling - passive) of `baselines/results/comparison.csv`.", ""]
    for stem, _, meta in agents:
        cfg = dict(meta.get("config", {}))
        algo = cfg.get("algo", "ppo")
        seed = meta.get("seed", 0)
        v = meta.get("versions", {})
        lines += [f"## `{stem}`", "",
                  f"Hyperparameters (the section `{env_id}` of `baselines/hyperparams/{algo}.yml` as training read it):",
                  "", "```yaml", yaml.safe_dump(cfg, sort_keys=True).rstrip(), "```", "",
                  "Versions: " + ", ".join(f"{k} {val}" for k, val in sorted(v.items()) if k != "platform") + ".", "",
                  "Reproduce (bit for bit on the same versions and thread counts):", "", "```bash",
                  f"python -m baselines.train --algo {algo} --env {env_id} --seed {seed} --ship baselines/trained --fresh",
                  "```", "", "Replay and evaluate:", "", "```bash",
                  f"python -m baselines.replay --env {env_id} --agent baselines/trained/{env_id}/{stem}.zip --out {stem}.mp4",
                  f"python -m baselines.compare --shipped --env {env_id}",
                  "```", "", "```python",
                  "from baselines.policies import SB3Agent",
                  f"agent = SB3Agent.load(\"baselines/trained/{env_id}/{stem}.zip\")   # no unpickling",
                  f"venv = agent.make_env(\"{env_id}\", num_envs=1, seed=0)",
                  "obs = venv.reset(); agent.reset()",
                  "action = agent.predict(obs, episode_start=[True])",
                  "```", ""]
        if meta.get("command"):
            lines += [f"Recorded training command: `{meta['command']}`.", ""]
    return "\n".join(lines)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m baselines.cards", description=__doc__.splitlines()[0])
    p.add_argument("--trained", type=Path, default=TRAINED)
    p.add_argument("--results", type=Path, default=RESULTS)
    p.add_argument("--videos", action="store_true", help="also write <agent>.mp4 (one evaluation episode)")
    p.add_argument("--env", action="append", help="only these env ids")
    args = p.parse_args(argv)
    results = _results(args.results)
    for folder in sorted(d for d in args.trained.iterdir() if d.is_dir()):
        env_id = folder.name
        if args.env and env_id not in args.env:
            continue
        if args.videos:
            from baselines import replay

            for stem, _, _ in _agents(folder):
                frames = replay.agent_frames(env_id, folder / f"{stem}.zip", 1, replay.EVAL_SEED, None, 240)
                replay.write(frames, folder / f"{stem}.mp4", fps=20)
        (folder / "README.md").write_text(card(env_id, folder, results))
        print(f"{folder / 'README.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
