"""``viscogym reproduce``: the paper's results as figures, tables and a summary (:mod:`viscogym.reproduce`)."""
from __future__ import annotations

import argparse

HELP = "the paper's results as figures, tables and a summary (sweeps on a local pool or Ray)"
DEFAULT_OUT = "reproduce-out"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("names", nargs="*", metavar="NAME", help="results to reproduce (default: all; see --list)")
    p.add_argument("--quick", action="store_true", help="reduced version for CI: N = 30, smaller grids")
    p.add_argument("--backend", choices=("local", "ray"), default="local",
                   help="local process pool (default) or Ray tasks")
    p.add_argument("--address", default=None,
                   help="address of an existing Ray cluster (e.g. auto or ray://host:10001); "
                        "default: start a local Ray in-process")
    p.add_argument("--out", default=DEFAULT_OUT, help=f"output directory (default: {DEFAULT_OUT})")
    p.add_argument("--workers", type=int, default=None, help="worker processes / Ray CPUs (default: all CPUs)")
    p.add_argument("--fresh", action="store_true", help="discard stored sweep results in OUT/sweep.jsonl")
    p.add_argument("--list", action="store_true", help="list the result names and exit")
    p.add_argument("--strict", action="store_true", help="exit with status 1 if a summary row disagrees")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")


def run(args: argparse.Namespace) -> int:
    from viscogym.reproduce.runner import main_from_args

    return main_from_args(args)
