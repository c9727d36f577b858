"""``python -m viscogym ...`` is ``viscogym ...``."""
from viscogym.cli import entry

entry()
