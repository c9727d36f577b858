"""The ``viscogym`` command line.

    viscogym measure SCENE [--set section.key=value ...] [--json]
    viscogym scenes
    viscogym bench [physics|env] [--json] [--quick]

Every subcommand is one entry of :data:`COMMANDS`: a name mapped to a function that adds its
arguments to a sub-parser and a function that runs it and returns the exit code. Bad scenes and
diverged simulations print one line to stderr and exit with status 2.
"""
from __future__ import annotations

import argparse
import json
import sys
from typing import Callable, NamedTuple

from viscogym import __version__


class Command(NamedTuple):
    help: str
    add_arguments: Callable[[argparse.ArgumentParser], None]
    run: Callable[[argparse.Namespace], int]


# ---------------------------------------------------------------------------------------- measure
def _measure_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("scene", help="scene file, or the name of a shipped scene (see `viscogym scenes`)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="SECTION.KEY=VALUE",
                   help="override a scene value, e.g. --set run.beats=20 (repeatable; TOML values)")
    p.add_argument("--json", action="store_true",
                   help="print one JSON object with the keys omega_tau, omega1_tau, speed, amplitude, "
                        "beats, wall_s (null where undefined)")


def _measure(args: argparse.Namespace) -> int:
    from viscogym.analysis.measure import KEYS, measure
    from viscogym.simulation.scene import load_scene

    scene = load_scene(args.scene, args.overrides)
    result = measure(scene)
    if args.json:
        print(json.dumps({k: result[k] for k in KEYS}))
        return 0
    f, fld = scene.flagellum, scene.field
    field = "uniform" if fld.kind == "uniform" else f"{fld.kind}, alpha = {fld.alpha:g}"
    print(f"scene {args.scene}: N = {f.beads}, C0 L = {f.c0:g}, Sp^4 = {f.sp4:g}, field {field}, "
          f"integrator {scene.integrator.kind}")
    rows = [
        ("Omega tau", result["omega_tau"], f"rotation rate, fitted after {scene.run.transient} transient beats"),
        ("Omega1 tau", result["omega1_tau"], "Omega / (alpha cos theta)"),
        ("speed", result["speed"], "L / tau"),
        ("amplitude", result["amplitude"], "A_b / L"),
        ("beats", result["beats"], "simulated"),
        ("wall", result["wall_s"], "seconds of simulation, compile excluded"),
    ]
    for name, value, note in rows:
        text = "-" if value is None else (f"{value:d}" if isinstance(value, int) else f"{value:.6g}")
        print(f"  {name:<11} {text:>12}   {note}")
    return 0


# ----------------------------------------------------------------------------------------- scenes
def _scenes_arguments(p: argparse.ArgumentParser) -> None:
    pass


def _scenes(args: argparse.Namespace) -> int:
    from viscogym.simulation.scene import SceneError, load_scene, shipped_scenes

    for name in shipped_scenes():
        try:
            text = load_scene(name).description
        except SceneError as err:
            text = f"(invalid: {' '.join(str(err).split())})"
        print(f"{name:<32} {text}")
    return 0


# ---------------------------------------------------------------------------------------- passive
def _passive_arguments(p: argparse.ArgumentParser) -> None:
    from viscogym.envs.passive import add_arguments

    add_arguments(p)


def _passive(args: argparse.Namespace) -> int:
    from viscogym.envs.passive import run

    return run(args)


# -------------------------------------------------------------------------------------- reproduce
def _reproduce_arguments(p: argparse.ArgumentParser) -> None:
    from viscogym.reproduce import add_arguments

    add_arguments(p)


def _reproduce(args: argparse.Namespace) -> int:
    from viscogym.reproduce import run

    return run(args)


# ------------------------------------------------------------------------------------------ bench
def _bench_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("target", nargs="?", default="physics", choices=["physics", "env"],
                   help="physics: the integrators' speed-accuracy trade (default); env: environment steps/s")
    p.add_argument("--json", action="store_true", help="print the same rows as one JSON object")
    p.add_argument("--quick", action="store_true", help="a reduced run (smoke test)")


def _bench(args: argparse.Namespace) -> int:
    argv = (["--json"] if args.json else []) + (["--quick"] if args.quick else [])
    if args.target == "env":
        from viscogym.bench.envs import main_env_bench
        return main_env_bench(argv)
    from viscogym.bench.physics import main as bench_main
    return bench_main(argv)


COMMANDS: dict[str, Command] = {
    "measure": Command("run a scene and report rotation rate, Omega1, speed and amplitude",
                       _measure_arguments, _measure),
    "scenes": Command("list the shipped scenes", _scenes_arguments, _scenes),
    "passive": Command("the passive benchmark through ViscotaxisPaper-v0: Omega(theta) and Omega1 "
                       "against the paper's 0.02196", _passive_arguments, _passive),
    "reproduce": Command("the paper's results as figures, tables and a summary (sweeps on a local pool or Ray)",
                         _reproduce_arguments, _reproduce),
    "bench": Command("benchmark: integrators side by side (default), or the environments (bench env)",
                     _bench_arguments, _bench),
}


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="viscogym", description="Beating-flagellum viscotaxis simulator.")
    parser.add_argument("--version", action="version", version=f"viscogym {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name, cmd in COMMANDS.items():
        cmd.add_arguments(sub.add_parser(name, help=cmd.help, description=cmd.help))
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``viscogym`` console script; returns the exit status."""
    from viscogym.simulation.scene import SceneError
    from viscogym.simulation.swimmers import SimulationDiverged

    args = build_parser().parse_args(argv)
    try:
        return COMMANDS[args.command].run(args)
    except (SceneError, SimulationDiverged) as err:
        message = " ".join(str(err).split())
        print(f"viscogym {args.command}: error: {message}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
