"""``python -m viscogym.cli ...`` is ``viscogym ...``."""
import sys

from viscogym.cli import main

sys.exit(main())
