"""``viscogym scenes``: the shipped scene files and their descriptions."""
from __future__ import annotations

import argparse

HELP = "list the shipped scenes"


def add_arguments(p: argparse.ArgumentParser) -> None:
    """No options."""


def run(args: argparse.Namespace) -> int:
    from viscogym.simulation import SceneError, load_scene, shipped_scenes

    for name in shipped_scenes():
        try:
            text = load_scene(name).description
        except SceneError as err:
            text = f"(invalid: {' '.join(str(err).split())})"
        print(f"{name:<32} {text}")
    return 0
