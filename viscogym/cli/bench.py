"""``viscogym bench [physics|env|spp|tolerance|actions|peer|ppo]``: the integrators' speed-accuracy trade (:mod:`viscogym.bench.physics`)
or the environments' throughput (:mod:`viscogym.bench.envs`)."""
from __future__ import annotations

import argparse

HELP = "benchmark: integrators side by side (default), or the environments (bench env)"
OPTIONS = {"physics": (), "env": ("env", "episodes", "beats", "beads"), "spp": ("accuracy",),
           "tolerance": ("plot",), "actions": (), "peer": ("beads",), "ppo": ()}
"""The options of each target beyond --quick and --json; any other is refused."""


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("target", nargs="?", default="physics", choices=["physics", "env", "spp", "tolerance", "actions", "peer", "ppo"],
                   help="physics: the integrators' speed-accuracy trade (default); env: environment steps/s; "
                        "spp: the orientation model against the bead chain; tolerance: integrator.tolerance "
                        "-> steps -> achieved error -> beats/s; actions: the implicit configurations' miss "
                        "against a converged run, passive and under random actions; peer: the same flagellum "
                        "in PyElastica (pip install viscogym[peer]), side by side; ppo: stable-baselines3 PPO's "
                        "training rate on both models against its own ceiling")
    p.add_argument("--plot", metavar="PNG", help="bench tolerance: draw the achieved error against beats/s")
    p.add_argument("--json", action="store_true", help="print the same rows as one JSON object")
    p.add_argument("--quick", action="store_true", help="a reduced run (smoke test)")
    p.add_argument("--accuracy", action="store_true",
                   help="bench spp: the orientation model's centre against the bead chain's, 256 seeded "
                        "swimmers in every shipped id's field (exit status 1 if any misses by > 2 %%)")
    env = p.add_argument_group("bench env only")
    env.add_argument("--env", default=None, help="environment id (default Viscotaxis-v0)")
    env.add_argument("--episodes", type=int, default=None,
                     help="episodes per configuration, a multiple of 64 (default 64; --quick 16 with x16 only)")
    env.add_argument("--beats", type=int, default=None, help="timed steps (beats) per episode (default 100; --quick 20)")
    env.add_argument("--beads", type=int, default=None, help="override N")


def _check_options(args: argparse.Namespace) -> None:
    """A --option of another target is refused (it would be ignored); a --plot name is checked before the run."""
    from viscogym.utils import files
    from viscogym.utils.validation import UsageError

    given = [k for k in sorted({k for keys in OPTIONS.values() for k in keys})
             if getattr(args, k) not in (None, False) and k not in OPTIONS[args.target]]
    if given:
        owners = [t for t, keys in OPTIONS.items() if given[0] in keys]
        raise UsageError(f"--{given[0]}: an option of `viscogym bench {' / '.join(owners)}`, not of bench {args.target}")
    if args.plot is not None:
        import matplotlib

        matplotlib.use("Agg")
        from matplotlib.figure import Figure

        kinds = Figure().canvas.get_supported_filetypes()
        suffix = args.plot.rsplit(".", 1)[-1].lower() if "." in args.plot else ""
        if suffix not in kinds:
            raise UsageError(f"--plot {args.plot}: expected a figure file ending in {', '.join('.' + k for k in sorted(kinds))}")
        files.output_file(args.plot, "--plot")


def run(args: argparse.Namespace) -> int:
    from viscogym.utils.validation import UsageError

    _check_options(args)
    if args.target == "tolerance":
        from viscogym.bench.tolerance import run as run_tolerance

        return run_tolerance(quick=args.quick, as_json=args.json, plot_path=args.plot)
    if args.target == "ppo":
        from viscogym.bench.ppo import run as run_ppo

        return run_ppo(quick=args.quick, as_json=args.json)
    if args.target == "peer":
        from viscogym.bench.peer import run as run_peer

        return run_peer(quick=args.quick, as_json=args.json, beads=args.beads)
    if args.target == "actions":
        from viscogym.bench.actions import run as run_actions

        return run_actions(quick=args.quick, as_json=args.json)
    if args.target == "spp":
        if args.accuracy:
            from viscogym.bench.orientation import run_accuracy

            return run_accuracy(num=16 if args.quick else 256, as_json=args.json)
        from viscogym.bench.orientation import run as run_spp

        return run_spp(quick=args.quick, as_json=args.json)
    if args.target == "physics":
        from viscogym.bench.physics import run as run_physics

        return run_physics(quick=args.quick, as_json=args.json)
    from viscogym.bench.envs import run as run_envs
    from viscogym.registration import ENVIRONMENTS

    if args.env is not None and args.env not in ENVIRONMENTS:
        raise UsageError(f"--env {args.env}: not a viscogym environment; allowed: {', '.join(ENVIRONMENTS)}")
    widest = 16 if args.quick else 64
    if args.episodes is not None and (args.episodes < widest or args.episodes % widest):
        raise UsageError(f"--episodes {args.episodes}: expected a multiple of {widest} (the widest configuration's "
                         "swimmers)")
    if args.beats is not None and not 1 <= args.beats <= 100_000:
        raise UsageError(f"--beats {args.beats}: expected a whole number from 1 to 100000")
    if args.beads is not None and not 3 <= args.beads <= 2000:
        raise UsageError(f"--beads {args.beads}: expected a whole number from 3 to 2000")
    return run_envs(env_id=args.env or "Viscotaxis-v0", episodes=args.episodes, beats=args.beats,
                    beads=args.beads, quick=args.quick, as_json=args.json)
