"""``viscogym reproduce``: every quantitative result of the paper as a figure, a table and a check.

    viscogym reproduce [NAME ...] [--quick] [--backend local|ray] [--address ADDR] [--out DIR] [--workers N]

Each NAME (default: all, see ``--list``) writes ``DIR/NAME.png`` (simulation with the paper's
analytic prediction drawn over it) and ``DIR/NAME.csv`` (the numbers behind it); the run ends with
``DIR/summary.md`` and ``DIR/summary.csv`` (quantity, the paper's value or claim, this project's
value, agreement within the stated tolerance), also printed; it covers the results of this run (run
without NAME for the whole table: stored points make that cheap). The simulations of all selected
figures run as one sweep (:mod:`viscogym.sweep`) whose results are appended to ``DIR/sweep.jsonl``
as they complete: a rerun, or a run of other figures sharing points, only computes what is missing
(``--fresh`` starts over). ``--quick`` uses N = 30 and smaller grids (a few minutes on 2 cores);
the full run uses N = 50, the paper's resolution.

This module only parses arguments; the work is in :mod:`viscogym.reproduce.runner`, the figures in
:mod:`.symmetric`, :mod:`.asymmetric` and :mod:`.elasticity`, the simulations in :mod:`.tasks`.
"""
from __future__ import annotations

import argparse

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
    from .runner import main_from_args
    return main_from_args(args)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="viscogym reproduce", description=__doc__.split("\n\n")[0])
    add_arguments(parser)
    return run(parser.parse_args(argv))
