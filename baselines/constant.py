"""The best constant beat: a hand-made baseline that never steers.

:class:`ConstantBeat` holds C0 L = c0_max x ``action`` at every beat, whatever it senses. For each
task the action is chosen by a sweep on training-side reset seeds (the :data:`SWEEP_ACTIONS`, each
on :data:`SWEEP_EPISODES` episodes from reset seed :data:`SWEEP_SEED`, far below the evaluation
seeds from 1,000,000), and the comparison evaluates the chosen one on the evaluation seeds like
every other policy (row ``constant``). Its row says how much of a learned policy's gain a better
beat alone would give, without any steering: the paper's outlook that a small Omega0 (a small
spontaneous curvature, a nearly symmetric beat) is what carries a swimmer deep into higher
viscosity.

    python -m baselines.constant [--env ID ...] [--out DIR]     # the sweep -> DIR/constant.csv

The shipped sweep is ``baselines/results/constant.csv`` (every point, its mean return and 95 %
interval, and the chosen action per task: the largest mean).
"""
from __future__ import annotations

import csv
import sys
from pathlib import Path

import numpy as np

from .steering import Policy

SWEEP_ACTIONS = tuple(round(a, 2) for a in np.linspace(-1.0, 1.0, 21))
"""The actions tried (C0 L = c0_max x action; c0_max = 0.3 in every task: steps of 0.03 in C0 L)."""
SWEEP_EPISODES = 32
SWEEP_SEED = 0
"""Reset seed of the sweep's first episode (episode i: SWEEP_SEED + i), on the training side."""
RESULTS = Path(__file__).parent / "results" / "constant.csv"
FIELDS = ("env_id", "action", "c0_L", "episodes", "return_mean", "return_ci95", "chosen")


class ConstantBeat(Policy):
    """The same action at every beat: C0 L = c0_max x ``action`` (action in [-1, 1])."""

    name = "constant"
    observations = None

    def __init__(self, action: float = 0.0):
        super().__init__()
        if not -1.0 <= float(action) <= 1.0:
            raise ValueError(f"action = {action!r}: expected a number in [-1, 1]")
        self.action = float(action)

    def _act(self, obs, info):
        return np.full(obs.shape[0], self.action)


def sweep(env_id: str, actions=SWEEP_ACTIONS, episodes: int = SWEEP_EPISODES, seed: int = SWEEP_SEED,
          beats: int | None = None) -> list[dict]:
    """The mean return of each constant action on ``env_id`` (rows of :data:`FIELDS`), the best one
    marked ``chosen``."""
    import gymnasium as gym

    from .evaluation import mean_ci, rollout

    c0_max = gym.make(env_id).unwrapped.scene.env.c0_max
    rows = []
    for a in actions:
        ep = rollout(ConstantBeat(a), env_id, episodes, seed, beats)
        mean, ci = mean_ci(ep.returns())
        rows.append({"env_id": env_id, "action": float(a), "c0_L": round(c0_max * float(a), 6), "episodes": episodes,
                     "return_mean": mean, "return_ci95": ci, "chosen": 0})
    best = max(range(len(rows)), key=lambda i: rows[i]["return_mean"])
    rows[best]["chosen"] = 1
    return rows


def read(path: Path = RESULTS) -> list[dict]:
    """The rows of a sweep file (numbers as numbers); ValueError with one line if it cannot be read."""
    from viscogym.utils import files

    try:
        rows = list(csv.DictReader(files.read_text(path, "constant-beat sweep").splitlines()))
        return [{**r, "action": float(r["action"]), "return_mean": float(r["return_mean"]),
                 "chosen": int(r["chosen"])} for r in rows]
    except (files.UserFileError, KeyError, TypeError, ValueError) as exc:
        raise ValueError(f"{path}: cannot read the constant-beat sweep ({exc}); make it with "
                         "python -m baselines.constant") from None


def chosen(env_id: str, path: Path = RESULTS) -> dict:
    """The row of the sweep file ``path`` chosen for ``env_id`` (its action and C0 L)."""
    rows = [r for r in read(path) if r["env_id"] == env_id and r["chosen"]]
    if len(rows) != 1:
        raise ValueError(f"{path}: no chosen action for {env_id}; make it with python -m baselines.constant --env {env_id}")
    return rows[0]


def for_env(env_id: str, path: Path = RESULTS) -> ConstantBeat:
    """The chosen constant beat of ``env_id`` in the sweep file ``path``."""
    return ConstantBeat(chosen(env_id, path)["action"])


def write(rows: list[dict], path: Path) -> None:
    import io

    from viscogym.utils import files

    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=FIELDS, lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: (f"{r[k]:.12g}" if isinstance(r[k], float) else r[k]) for k in FIELDS})
    files.write_atomic(path, buf.getvalue(), "constant-beat sweep")


def main(argv=None) -> int:
    from .cli import OneLineParser
    from .compare import ENVS

    ap = OneLineParser(prog="python -m baselines.constant", description=__doc__.split("\n\n")[0])
    ap.add_argument("--env", action="append", choices=ENVS, help="environment(s) (default all)")
    ap.add_argument("--episodes", type=int, default=SWEEP_EPISODES)
    ap.add_argument("--beats", type=int, help="episode length (default: the env's)")
    ap.add_argument("--out", default="out/constant", help="output directory (default out/constant)")
    args = ap.parse_args(argv)
    if not 1 <= args.episodes <= 10_000:
        ap.error(f"--episodes {args.episodes}: expected a whole number from 1 to 10000")
    if args.beats is not None and not 1 <= args.beats <= 100_000:
        ap.error(f"--beats {args.beats}: expected a whole number from 1 to 100000")
    from viscogym.utils.paths import OutputPathError, output_folder

    try:
        out = output_folder(args.out)
    except OutputPathError as exc:
        ap.error(str(exc))
    rows = []
    for env_id in args.env or ENVS:
        rows += sweep(env_id, episodes=args.episodes, beats=args.beats)
        best = next(r for r in rows if r["env_id"] == env_id and r["chosen"])
        print(f"{env_id}: best constant action {best['action']:+.2f} (C0 L = {best['c0_L']:+.3f}), "
              f"mean return {best['return_mean']:.4f} +- {best['return_ci95']:.4f} on {args.episodes} episodes")
    path = out / "constant.csv"
    write(rows, path)
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    from .cli import exit_with, run_command

    exit_with(run_command("python -m baselines.constant", main))
