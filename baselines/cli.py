"""The argument parser of the baselines' commands: a bad argument is one line and exit status 2."""
from __future__ import annotations

import argparse


class OneLineParser(argparse.ArgumentParser):
    def error(self, message):
        """One line (no usage block), exit status 2."""
        self.exit(2, f"{self.prog}: {message}\n")


BROKEN_PIPE = 141
INTERRUPTED = 130


def run_command(prog: str, main, argv=None) -> int:
    """``main(argv)`` as a command of the shell: a closed standard output (``>&-``), a full one and
    every OSError are one line and exit status 2, a reader that went away (``| head``) ends quietly
    with 141 and Ctrl-C with one line and 130, as the ``viscogym`` commands do."""
    import os
    import sys

    if sys.stdout is None:
        print(f"{prog}: error: standard output is closed", file=sys.stderr)
        return 2
    try:
        status = main(argv)
        sys.stdout.flush()         # a full disk or a closed pipe behind stdout shows here, not at exit
        return status
    except BrokenPipeError:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return BROKEN_PIPE
    except OSError as err:
        where = f"{err.filename}: " if err.filename else "standard output: " if err.errno == 28 else ""
        print(f"{prog}: error: {where}{err.strerror or err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"{prog}: interrupted", file=sys.stderr)
        return INTERRUPTED
