"""viscogym: a beating flagellum (bead-spring chain, resistive-force theory) in viscosity gradients."""

from viscogym.utils.version import VERSION as __version__  # noqa: E402,F401

import os  # noqa: E402
import signal  # noqa: E402
import sys  # noqa: E402
from pathlib import Path  # noqa: E402


def _started_as_command() -> bool:
    """Whether this process is the ``viscogym`` command (console script or ``python -m viscogym[.x]``)."""
    argv = list(getattr(sys, "orig_argv", sys.argv))
    if "-m" in argv[:-1]:
        return argv[argv.index("-m") + 1].split(".")[0] == "viscogym"
    return bool(sys.argv) and Path(sys.argv[0]).name == "viscogym"


def _interrupted_while_loading(signum, frame):
    os.write(2, b"viscogym: interrupted\n")
    os._exit(130)      # nothing is written yet: the command has not started


if _started_as_command():
    # Ctrl-C while numpy, numba and gymnasium still load (the first second of a command): one line
    # and 130, as the commands answer it later (viscogym.cli.main puts Python's handler back)
    try:
        signal.signal(signal.SIGINT, _interrupted_while_loading)
    except ValueError:     # not the main thread
        pass

from viscogym import registration  # noqa: E402,F401  (registers the Gymnasium environments; gymnasium only)
