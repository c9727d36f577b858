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
import os
import signal
import sys
import threading
import warnings

from viscogym.utils.validation import UsageError
from viscogym.utils.version import VERSION

INTERRUPTED = 130
"""Exit status after Ctrl-C (128 + SIGINT), as shells report it."""
BROKEN_PIPE = 141
"""Exit status when the reader of standard output went away (128 + SIGPIPE, as a shell reports it)."""

COMMANDS = ("measure", "scenes", "passive", "reproduce", "bench", "calibrate")
"""The command modules, in the order ``viscogym --help`` lists them."""


def command(name: str):
    """The module of command ``name``."""
    return importlib.import_module(f"viscogym.cli.{name}")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="viscogym", description="Beating-flagellum viscotaxis simulator.")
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
        from viscogym.simulation import SceneError, SimulationDiverged
        from viscogym.utils import files
        from viscogym.utils.paths import OutputPathError

        args = build_parser().parse_args(argv)
    except KeyboardInterrupt:
        print("viscogym: interrupted", file=sys.stderr)
        return INTERRUPTED

    def one_line(message, category, *rest, **kw):
        print(f"viscogym {args.command}: warning: {' '.join(str(message).split())}", file=sys.stderr)

    shown, warnings.showwarning = warnings.showwarning, one_line
    if sys.stdout is None:             # started with its standard output closed (>&-): say so, as Unix tools do
        print(f"viscogym {args.command}: error: standard output is closed", file=sys.stderr)
        return 2
    try:
        status = command(args.command).run(args)
        sys.stdout.flush()             # a full disk or a closed pipe behind stdout shows here, not at exit
        return status
    except BrokenPipeError:            # the reader went away (| head): stop quietly, as Unix tools do
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return BROKEN_PIPE
    except (SceneError, SimulationDiverged, UsageError, OutputPathError, files.UserFileError, files.OutputError) as err:
        message = " ".join(str(err).split())
        print(f"viscogym {args.command}: error: {message}", file=sys.stderr)
        return 2
    except OSError as err:             # a full disk, a file-size limit, a file that went away: one line
        where = f"{err.filename}: " if err.filename else ""
        print(f"viscogym {args.command}: error: {where}{err.strerror or err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"viscogym {args.command}: interrupted", file=sys.stderr)
        return INTERRUPTED
    finally:
        warnings.showwarning = shown


def entry(argv: list[str] | None = None) -> None:
    """The console script and ``python -m viscogym``: :func:`main`, then exit with its status,
    ignoring Ctrl-C while the interpreter shuts down (the command is done by then)."""
    status = main(argv)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if status == INTERRUPTED:          # stop now: an import that the interrupt cut short can make the
        for stream in (sys.stdout, sys.stderr):   # teardown re-raise it (exit by SIGINT, not 130)
            try:
                if stream is not None:
                    stream.flush()
            except (OSError, ValueError):
                pass
        os._exit(status)
    sys.exit(status)


if __name__ == "__main__":
    entry()
