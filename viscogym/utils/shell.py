"""A Python function run as a shell command: every refusal is one line on stderr, and the exit
statuses are the ones Unix tools use (2 for bad input, 130 after Ctrl-C, 141 for a reader that went
away, 143 after SIGTERM). Shared by the ``viscogym`` commands and the ``python -m baselines.*`` commands."""
from __future__ import annotations

import argparse
import os
import sys

INTERRUPTED = 130
"""Exit status after Ctrl-C (128 + SIGINT), as shells report it."""
BROKEN_PIPE = 141
"""Exit status when the reader of standard output went away (128 + SIGPIPE, as a shell reports it)."""
TERMINATED = 143
"""Exit status after SIGTERM (128 + SIGTERM)."""


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised where Ctrl-C would be (:func:`stop_on_sigterm`), so that the same clean-up runs:
    workers stopped, locks freed, no partial file left."""


def _raise_terminated(signum, frame):
    raise Terminated


def stop_on_sigterm() -> None:
    """Make SIGTERM raise :class:`Terminated` in the main thread (a no-op elsewhere)."""
    import signal
    import threading

    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, _raise_terminated)


def as_one_line(text) -> str:
    """``text`` with every run of white space (line breaks too) as one space."""
    return " ".join(str(text).split())


class OneLineParser(argparse.ArgumentParser):
    """argparse with a bad argument as one line (no usage block) and exit status 2; the parsers of
    sub-commands made by ``add_subparsers().add_parser`` are of this class too."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {as_one_line(message)}\n")


def os_error_line(err: OSError) -> str:
    """One line for an OSError: the file it names and its reason; a full disk without a file name is
    standard output (the only file written without one)."""
    import errno

    where = f"{err.filename}: " if err.filename else "standard output: " if err.errno == errno.ENOSPC else ""
    return as_one_line(f"{where}{err.strerror or err}")


def run_command(prog: str, body, refusals: tuple = ()) -> int:
    """``body()`` (returning the exit status) as a shell command named ``prog``.

    A closed standard output (``>&-``), a full one, an exception of ``refusals`` and every other
    OSError are one line and exit status 2; a reader that went away (``| head``) ends quietly with
    141; Ctrl-C is one line and 130."""
    if sys.stdout is None:             # started with its standard output closed: say so, as Unix tools do
        print(f"{prog}: error: standard output is closed", file=sys.stderr)
        return 2
    try:
        status = body()
        sys.stdout.flush()             # a full disk or a closed pipe behind stdout shows here, not at exit
        return status
    except BrokenPipeError:            # the reader went away: stop quietly, and let the exit not flush again
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return BROKEN_PIPE
    except refusals as err:
        print(f"{prog}: error: {as_one_line(err)}", file=sys.stderr)
        return 2
    except OSError as err:             # a full disk, a file-size limit, a file that went away
        print(f"{prog}: error: {os_error_line(err)}", file=sys.stderr)
        return 2
    except Terminated:
        print(f"{prog}: terminated", file=sys.stderr)
        return TERMINATED
    except KeyboardInterrupt:
        print(f"{prog}: interrupted", file=sys.stderr)
        return INTERRUPTED


def exit_with(status: int) -> None:
    """Leave the interpreter with ``status``, ignoring Ctrl-C from here on (the command is done). After
    an interrupt it stops at once, without the interpreter's teardown: an import that the interrupt cut
    short can make the teardown raise it again (the process would die by SIGINT, not exit with 130),
    and the teardown of torch and numba takes over a second."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if hasattr(signal, "SIGTERM"):
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
    if status in (INTERRUPTED, TERMINATED):
        for stream in (sys.stdout, sys.stderr):
            try:
                if stream is not None:
                    stream.flush()
            except (OSError, ValueError):
                pass
        os._exit(status)
    sys.exit(status)
