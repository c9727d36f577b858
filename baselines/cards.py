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

import csv
import io
import sys
from pathlib import Path

import yaml

from viscogym.utils.shell import OneLineParser, as_one_line

HERE = Path(__file__).parent
TRAINED = HERE / "trained"
RESULTS = HERE / "results" / "comparison.csv"
ALGO_NAMES = {"ppo": "PPO (stable-baselines3)", "ppo_lstm": "RecurrentPPO (sb3-contrib, LSTM policy)",
              "sac": "SAC (stable-baselines3)"}


def _agents(folder: Path) -> list[tuple[str, str, dict]]:
    """(file stem, row name in the comparison, training metadata) of each shipped agent in
    ``folder``, found and named as :func:`baselines.compare.ppo_models` finds and names them."""
    from viscogym.utils import files

    from baselines.compare import ppo_models
    from baselines.metadata import check_metadata

    found = [(name, z.with_suffix(".json")) for name, z, _ in ppo_models(folder.name, "shipped", folder.parent)]
    return [(meta.stem, name, check_metadata(files.read_json(meta, "agent metadata"), meta))
            for name, meta in found if meta.exists()]


def _results(path: Path) -> dict[tuple[str, str], dict]:
    """The rows of a comparison table by (env id, policy), read with the bounded reader ({} if it is
    missing); ValueError with one line if it is not a comparison table."""
    from viscogym.utils import files

    if not path.exists():
        return {}
    rows = list(csv.DictReader(io.StringIO(files.read_text(path, "--results", 64 << 20), newline="")))
    if rows and not {"env_id", "policy"} <= set(rows[0]):
        raise ValueError(f"--results {path}: not a comparison table (columns {', '.join(map(str, rows[0]))[:80]})")
    return {(row["env_id"], row["policy"]): row for row in rows}


def _stopped_by(path: Path, meta: dict) -> str:
    """"plateau" (the stop rule ended the run), else "budget" and whether the curve meets the
    default rule at its end (:mod:`baselines.stopping`)."""
    from baselines.stopping import DEFAULTS, plateaued
    from baselines.train import read_curve

    if meta.get("stopped_by") == "plateau":
        return "plateau"
    return "budget (curve " + ("meets" if plateaued(read_curve(path), DEFAULTS) else "does not meet") + " the rule)"


def card(env_id: str, folder: Path, results: dict) -> str:
    """The README.md text of the agents in ``folder``."""
    from baselines.train import read_curve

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
                     f"{_stopped_by(folder / f'{stem}.csv', meta)} | {len(read_curve(folder / f'{stem}.csv'))} | "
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


HARD = {"Viscotaxis-v0": "nothing: the compass and the gradient direction are known",
        "ViscotaxisRandomGradient-v0": "the gradient direction must be inferred from the path",
        "ViscotaxisNoisy-v0": "rotational noise, Pe = 2",
        "ViscotaxisEgocentric-v0": "no compass: temporal sensing and the body's own turn only",
        "ViscotaxisLandscape-v0": "local maxima; a new landscape per episode"}
RULE_NAMES = {"landscape": "landscape climber", "sensing": "sensing heuristic"}
README = HERE.parent / "README.md"
TABLE_START, TABLE_END = "<!-- task table: python -m baselines.cards -->", "<!-- end of the task table -->"


def _ret(row: dict, top: bool = False) -> str:
    text = f"{float(row['return_mean']):.3f} +- {float(row['return_ci95']):.3f}"
    return text + (f" (top {row['top_reached']}/{row['episodes']})" if top else "")


def _constant_c0(env_id: str) -> float:
    """C0 L of the constant beat chosen for ``env_id`` (baselines/results/constant.csv)."""
    from baselines import constant

    return float(constant.chosen(env_id)["c0_L"])


def task_table(results: dict, trained: Path = TRAINED) -> str:
    """The README's table of every task: passive, the best hand-made rule without privileged
    information, each learned algorithm (pooled over its seeds, with its beats and wall time per seed,
    how its runs stopped and the load), the oracle and the ceiling, all from the reference table and
    the agents' metadata."""
    from baselines.compare import ALGO_LABELS, ENVS, LANDSCAPES
    from baselines.statistics import RULES

    lines = ["| task | what makes it hard | passive | best constant beat (no steering) | best hand-made (no privileged "
             "information) | learned (seeds pooled; beats and wall time per seed, load) | ceiling |",
             "|---|---|---|---|---|---|---|"]
    for env_id in ENVS:
        rows = {p: r for (e, p), r in results.items() if e == env_id}
        if not rows:
            continue
        top = env_id in LANDSCAPES
        rules = [r for p, r in rows.items() if p in RULES]
        best = max(rules, key=lambda r: float(r["return_mean"])) if rules else None
        agents = _agents(trained / env_id) if (trained / env_id).is_dir() else []
        learned = []
        for algo, label in ALGO_LABELS.items():
            pooled = rows.get(f"{algo} (seeds pooled)")
            metas = [m for _, name, m in agents if name.startswith(f"{algo} seed")]
            if pooled is None or not metas:
                continue
            beats = sorted(int(m["timesteps"]) for m in metas)
            walls = sorted(float(m["wall_s"]) for m in metas)
            loads = [x for m in metas for x in (m.get("load_average") or [])]
            stopped = sum(m.get("stopped_by") == "plateau" for m in metas)
            span = (lambda v, f: f(v[0]) if v[0] == v[-1] else f"{f(v[0])}-{f(v[-1])}")
            learned.append(f"{label} {_ret(pooled, top)}: {len(metas)} seeds, {span(beats, lambda x: f'{x:,}')} beats, "
                           f"{span(walls, lambda x: f'{x:.0f}')} s"
                           + (f", load {min(loads):.1f}-{max(loads):.1f}" if loads else "")
                           + (f", {stopped} of {len(metas)} stopped by the rule" if stopped < len(metas) else ""))
        first = next(iter(rows.values()))
        ceiling = f"{float(first['ceiling']):.3f}"
        if top:
            ceiling += f" +- {float(first['ceiling_ci95']):.3f} (per-episode ln(eta_max / eta_start) + 1)"
        if "oracle" in rows:
            ceiling += f"; oracle {_ret(rows['oracle'])}"
        const = rows.get("constant")
        lines.append(f"| `{env_id}` | {HARD.get(env_id, '')} | {_ret(rows['passive'], top)} | "
                     + (f"C0 L = {_constant_c0(env_id):+.2f}: {_ret(const, top)}" if const else "-") + " | "
                     + (f"{RULE_NAMES.get(best['policy'], best['policy'])} {_ret(best, top)}" if best else "-") + " | "
                     + ("; ".join(learned) or "-") + f" | {ceiling} |")
    return "\n".join(lines)


def readme_with_table(text: str, table: str) -> str:
    """``text`` (the README) with the part between TABLE_START and TABLE_END replaced by ``table``."""
    head, sep, rest = text.partition(TABLE_START)
    _, sep2, tail = rest.partition(TABLE_END)
    if not sep or not sep2:
        raise SystemExit(f"{README}: no {TABLE_START} ... {TABLE_END} block to write the task table into")
    return f"{head}{TABLE_START}\n{table}\n{TABLE_END}{tail}"


def main(argv=None) -> int:
    p = OneLineParser(prog="python -m baselines.cards", description=__doc__.splitlines()[0])
    p.add_argument("--trained", type=Path, default=TRAINED)
    p.add_argument("--results", type=Path, default=RESULTS)
    p.add_argument("--videos", action="store_true", help="also write <agent>.mp4 (one evaluation episode)")
    p.add_argument("--env", action="append", help="only these env ids")
    args = p.parse_args(argv)
    def refuse(message) -> int:
        print(f"{p.prog}: error: {as_one_line(message)}", file=sys.stderr)
        return 2

    try:
        results = _results(args.results)
    except ValueError as err:          # files.UserFileError too
        return refuse(err)
    if not args.trained.is_dir():
        return refuse(f"--trained {args.trained}: no such folder; expected the folder of the agents (baselines/trained)")
    for folder in sorted(d for d in args.trained.iterdir() if d.is_dir()):
        env_id = folder.name
        if args.env and env_id not in args.env:
            continue
        try:
            if args.videos:
                from baselines import replay

                for stem, _, _ in _agents(folder):
                    frames = replay.agent_frames(env_id, folder / f"{stem}.zip", 1, replay.EVAL_SEED, None, 240)
                    replay.write(frames, folder / f"{stem}.mp4", fps=20)
            text = card(env_id, folder, results)
        except ValueError as err:      # a damaged agent file (files.UserFileError too): one line
            return refuse(err)
        (folder / "README.md").write_text(text)
        print(f"{folder / 'README.md'}")
    if README.exists() and not args.env:
        README.write_text(readme_with_table(README.read_text(), task_table(results, args.trained)))
        print(f"{README} (the task table)")
    return 0


if __name__ == "__main__":
    from .cli import exit_with, run_command

    exit_with(run_command("python -m baselines.cards", main))
