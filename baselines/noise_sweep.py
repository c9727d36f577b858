"""Return against the Peclet number on ViscotaxisNoisy-v0: how much rotational noise steering beats.

    python -m baselines.noise_sweep [--pe 0.5 1 2 4 8 inf] [--episodes 50] [--out out/noise-sweep]

Pe = Omega1 alpha / D_r at the start (Omega1 = 0.02235 at N = 30, alpha = 0.4; inf: no noise). For
each Pe it runs the same seeded episodes with the passive swimmer, the compass heuristic
(``heuristic``) and the shipped PPO agent of Viscotaxis-v0 (trained without noise), prints a row
with mean returns and 95 % intervals, and appends it to ``OUT/noise-sweep.csv`` at once (an
interrupted sweep keeps its rows; a rerun skips the Pe values already there). At the end it draws
``OUT/noise-sweep.png``.
"""
from __future__ import annotations

import csv
import math
import sys
from pathlib import Path

from viscogym.utils import files
from viscogym.utils.shell import OneLineParser

OMEGA1_ALPHA = 0.02235 * 0.4
"""Omega1 alpha of Viscotaxis-v0 at the start, 1 / tau (docs/environments.md)."""
ENV_ID = "ViscotaxisNoisy-v0"
POLICIES = ("passive", "heuristic", "ppo")
COLUMNS = ["pe", "rotational_diffusion"] + [f"{p}_{k}" for p in POLICIES for k in ("mean", "ci95")]


def rotational_diffusion(pe: float) -> float:
    """D_r (1 / tau) of Peclet number pe (0 for pe = inf)."""
    return 0.0 if math.isinf(pe) else OMEGA1_ALPHA / pe


def evaluate(pe: float, episodes: int, agent) -> dict:
    from baselines.evaluation import mean_ci, rollout
    from baselines.policies import make

    d = rotational_diffusion(pe)
    row = {"pe": pe, "rotational_diffusion": d}
    for name in POLICIES:
        policy = agent if name == "ppo" else make(name)
        ep = rollout(policy, ENV_ID, episodes=episodes, overrides={"noise.rotational_diffusion": d})
        row[f"{name}_mean"], row[f"{name}_ci95"] = mean_ci(ep.returns())
    return row


def plot(rows: list[dict], path: Path) -> Path:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = sorted(rows, key=lambda r: r["pe"])
    finite = [r for r in rows if math.isfinite(r["pe"])]
    fig, ax = plt.subplots(figsize=(6, 4))
    for name in POLICIES:
        x = [r["pe"] for r in finite]
        ax.errorbar(x, [r[f"{name}_mean"] for r in finite], yerr=[r[f"{name}_ci95"] for r in finite],
                    marker="o", capsize=3, label=name)
        quiet = [r for r in rows if math.isinf(r["pe"])]
        if quiet:
            ax.axhline(quiet[0][f"{name}_mean"], ls=":", lw=0.8, color=ax.lines[-1].get_color())
    if finite:
        ax.set_xscale("log")
        ax.set_xticks([r["pe"] for r in finite], [f"{r['pe']:g}" for r in finite])
        ax.minorticks_off()
    ax.set_xlabel("Pe = Omega1 alpha / D_r (dotted: no noise)")
    ax.set_ylabel(f"mean return, {ENV_ID} (ln eta climbed)")
    ax.legend()
    fig.tight_layout()
    files.save_figure(fig, path, dpi=120)
    plt.close(fig)
    return path


def main(argv: list[str] | None = None) -> int:
    ap = OneLineParser(prog="python -m baselines.noise_sweep", description=__doc__.splitlines()[0])
    ap.add_argument("--pe", type=float, nargs="+", default=[0.5, 1.0, 2.0, 4.0, 8.0, math.inf])
    ap.add_argument("--episodes", type=int, default=50)
    ap.add_argument("--out", default="out/noise-sweep")
    args = ap.parse_args(argv)
    if any(not (p > 0) for p in args.pe) or args.episodes < 2:
        print("noise_sweep: error: --pe values must be > 0 (inf for no noise), --episodes >= 2", file=sys.stderr)
        return 2
    from baselines.compare import SHIPPED_DIR, load_ppo
    from viscogym.utils.paths import OutputPathError, output_folder

    try:
        out = output_folder(args.out)
    except OutputPathError as err:
        print(f"noise_sweep: error: {err}", file=sys.stderr)
        return 2
    table = out / "noise-sweep.csv"
    rows = []
    if table.exists():
        with open(table, newline="") as fh:
            rows = [{k: float(v) for k, v in r.items()} for r in csv.DictReader(fh)]
    done = {r["pe"] for r in rows}
    agent = load_ppo("ppo", SHIPPED_DIR / "Viscotaxis-v0" / "seed0.zip")
    print(f"{'Pe':>6} {'D_r':>9}" + "".join(f" {p:>16}" for p in POLICIES), flush=True)
    try:
        for pe in args.pe:
            if pe in done:
                continue
            row = evaluate(pe, args.episodes, agent)
            new = not table.exists()
            with open(table, "a", newline="") as fh:
                writer = csv.DictWriter(fh, fieldnames=COLUMNS)
                if new:
                    writer.writeheader()
                writer.writerow(row)
            rows.append(row)
            print(f"{pe:>6g} {row['rotational_diffusion']:>9.5f}"
                  + "".join(f" {row[p + '_mean']:>7.3f} +- {row[p + '_ci95']:.3f}" for p in POLICIES), flush=True)
    except KeyboardInterrupt:
        print(f"noise_sweep: interrupted; rows so far in {table}", file=sys.stderr)
        return 130
    print(f"table: {table}; figure: {plot(rows, out / 'noise-sweep.png')}")
    return 0


if __name__ == "__main__":
    from .cli import exit_with, run_command

    exit_with(run_command("python -m baselines.noise_sweep", main))
