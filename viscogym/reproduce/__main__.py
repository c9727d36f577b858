"""``python -m viscogym.reproduce ...`` is ``viscogym reproduce ...``."""
import sys

from viscogym.cli import main

if __name__ == "__main__":
    sys.exit(main(["reproduce", *sys.argv[1:]]))
