"""``python -m viscogym ...`` is ``viscogym ...``."""
import sys

from viscogym.cli import main

sys.exit(main())
