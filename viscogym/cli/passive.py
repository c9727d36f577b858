"""``viscogym passive``: the passive benchmark through ViscotaxisPaper-v0 (:mod:`viscogym.envs.passive`)."""
from __future__ import annotations

import argparse

MAX_ANGLES = 4096
"""Most start angles (one swimmer each) of the passive benchmark."""
MAX_BEATS = 1_000_000
"""Most beats of an episode (the environments' env.max_beats)."""

HELP = ("the passive benchmark through ViscotaxisPaper-v0: Omega(theta) and Omega1 from observations, "
        "against the paper's value (exit status 1 outside 3 %%)")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--angles", type=int, default=8, help="start angles, evenly over [-pi, pi) (default 8)")
    p.add_argument("--alphas", type=float, nargs="+", default=[0.2, 0.4], help="field gradients (default 0.2 0.4)")
    p.add_argument("--beats", type=int, default=12, help="beats per episode after the warm-up beat (default 12)")
    p.add_argument("--transient", type=int, default=2, help="beats left out of the fit, warm-up included (default 2)")
    p.add_argument("--beads", type=int, default=None, help="override N (default: the scene's 50)")
    p.add_argument("--out", default="out", help="folder for passive-omega.png and passive.csv (default out)")


def run(args: argparse.Namespace) -> int:
    """Print the table and Omega1, write the plot and the CSV; 0 if within 3 % of the paper, else 1."""
    import csv
    import math

    from viscogym.utils.validation import UsageError
    from viscogym.envs.passive import plot, report, run_passive
    from viscogym.utils.paths import output_folder

    if not 1 <= args.angles <= MAX_ANGLES:
        raise UsageError(f"--angles = {args.angles}: allowed 1 to {MAX_ANGLES}")
    if args.beats > MAX_BEATS:
        raise UsageError(f"--beats = {args.beats}: allowed 2 to {MAX_BEATS}")
    if args.transient < 0 or args.beats < args.transient + 2:
        raise UsageError(f"--beats = {args.beats}, --transient = {args.transient}: allowed transient >= 0 and "
                         f"beats >= transient + 2 (a slope needs two beats after the transient)")
    if not all(math.isfinite(a) and a != 0.0 for a in args.alphas):
        raise UsageError(f"--alphas = {args.alphas}: allowed finite, non-zero gradients")

    out = output_folder(args.out)
    kwargs = {} if args.beads is None else {"beads": args.beads}
    result = run_passive(args.angles, args.alphas, args.beats, args.transient, **kwargs)
    print(f"ViscotaxisPaper-v0: N = {result['beads']}, C0 = 0, {args.angles} start angles x alpha in "
          f"{args.alphas}, {args.beats} beats, fit after {args.transient}; {result['wall_s']:.1f} s")
    print(report(result))
    png = plot(result, out / "passive-omega.png")
    with open(out / "passive.csv", "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(result["rows"][0]))
        writer.writeheader()
        writer.writerows(result["rows"])
    print(f"plot: {png}; table: {out / 'passive.csv'}")
    return 0 if result["passed"] else 1
