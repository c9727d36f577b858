"""viscogym: a beating flagellum (bead-spring chain, resistive-force theory) in viscosity gradients."""

__version__ = "0.1.0"

import sys  # noqa: E402
from pathlib import Path  # noqa: E402

try:
    from viscogym.envs import registration  # noqa: F401  (registers the Gymnasium environments)
except KeyboardInterrupt:
    # Ctrl-C in the first second of `viscogym ...` / `python -m viscogym ...` (numpy, numba and
    # gymnasium still loading): one line and 130, as the commands answer it later
    if sys.argv and (sys.argv[0] == "-m" or Path(sys.argv[0]).name == "viscogym"):
        print("viscogym: interrupted", file=sys.stderr)
        raise SystemExit(130) from None
    raise
