"""``python -m viscogym.reproduce ...`` is ``viscogym reproduce ...``."""
import sys

from viscogym.cli import entry

if __name__ == "__main__":
    entry(["reproduce", *sys.argv[1:]])
