"""The ``viscogym`` command line: one module per command, all with the same small interface.

Every module ``viscogym.cli.<name>`` of :data:`COMMANDS` defines ``HELP`` (one line),
``add_arguments(parser)`` and ``run(args) -> int`` (the exit status), and imports its heavy
dependencies inside ``run`` only, so ``viscogym --help`` stays fast. Bad input (scenes, options)
and diverged simulations print one line to stderr and exit with status 2; Ctrl-C prints one line
and exits with status 130.

    viscogym measure SCENE [--set section.key=value ...] [--json]
    viscogym scenes
    viscogym passive [--angles 8] [--alphas 0.2 0.4] [--beats 12] [--transient 2] [--beads N] [--out DIR]
    viscogym reproduce [NAME ...] [--quick] [--backend local|ray] [--address ADDR] [--out DIR] ...
    viscogym bench [physics|env] [--quick] [--json] [--env ID] [--episodes K] [--beats K] [--beads N]
    viscogym calibrate SCENE --out rates.json [--set section.key=value ...] [--c0 K] [--sigma K] [--steps K]
"""
from __future__ import annotations

import argparse
import importlib
import signal
import sys
import threading
import warnings

from viscogym.utils.shell import (BROKEN_PIPE, INTERRUPTED, OneLineParser, as_one_line, exit_with, run_command,
                                  stop_on_sigterm)
from viscogym.utils.validation import UsageError
from viscogym.utils.version import VERSION

__all__ = ["BROKEN_PIPE", "COMMANDS", "INTERRUPTED", "build_parser", "command", "entry", "main"]

COMMANDS = ("measure", "scenes", "passive", "reproduce", "bench", "calibrate")
"""The command modules, in the order ``viscogym --help`` lists them."""


def command(name: str):
    """The module of command ``name``."""
    return importlib.import_module(f"viscogym.cli.{name}")


def build_parser() -> argparse.ArgumentParser:
    """The parser of every command; a bad argument is one line and exit status 2."""
    parser = OneLineParser(prog="viscogym", description="Beating-flagellum viscotaxis simulator.")
    parser.add_argument("--version", action="version", version=f"viscogym {VERSION}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in COMMANDS:
        mod = command(name)
        mod.add_arguments(sub.add_parser(name, help=mod.HELP, description=mod.HELP))
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``viscogym`` console script; returns the exit status."""
    try:
        if signal.getsignal(signal.SIGINT) is not signal.default_int_handler and \
                threading.current_thread() is threading.main_thread():
            signal.signal(signal.SIGINT, signal.default_int_handler)   # Ctrl-C is KeyboardInterrupt again
        stop_on_sigterm()              # SIGTERM cleans up as Ctrl-C does (workers, locks, partial files)
        from viscogym.simulation import SceneError, SimulationDiverged
        from viscogym.utils import files
        from viscogym.utils.paths import OutputPathError

        args = build_parser().parse_args(argv)
    except KeyboardInterrupt:
        print("viscogym: interrupted", file=sys.stderr)
        return INTERRUPTED

    def warning_line(message, category, *rest, **kw):
        print(f"viscogym {args.command}: warning: {as_one_line(message)}", file=sys.stderr)

    refusals = (SceneError, SimulationDiverged, UsageError, OutputPathError, files.UserFileError, files.OutputError)
    shown, warnings.showwarning = warnings.showwarning, warning_line
    try:
        return run_command(f"viscogym {args.command}", lambda: command(args.command).run(args), refusals)
    finally:
        warnings.showwarning = shown


def entry(argv: list[str] | None = None) -> None:
    """The console script and ``python -m viscogym``: :func:`main`, then exit with its status."""
    exit_with(main(argv))


if __name__ == "__main__":
    entry()
