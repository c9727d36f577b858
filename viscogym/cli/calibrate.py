"""``viscogym calibrate SCENE``: measure the orientation model's rates on the bead chain of a scene."""
from __future__ import annotations

import argparse

from viscogym.utils import files

HELP = "measure Omega0, Omega1, speed and drift of a scene's flagellum for the orientation model (model.kind = spp)"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("scene", help="scene file, or the name of a shipped scene (its flagellum is measured)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="SECTION.KEY=VALUE",
                   help="override a scene value (repeatable; TOML values)")
    p.add_argument("--out", required=True, help="the table to write (.json); the shipped tables are in "
                                                "viscogym/simulation/rates/")
    p.add_argument("--c0", type=int, default=21, metavar="K", help="nodes of C0 L over [-1, 1] (default 21)")
    p.add_argument("--sigma", type=int, default=17, metavar="K",
                   help="nodes of log10 Sp^4_eff over [0, 4] (default 17)")
    p.add_argument("--steps", type=int, default=None, metavar="K",
                   help="implicit steps per beat of the chain (default 384)")


def run(args: argparse.Namespace) -> int:
    import numpy as np

    from viscogym.analysis import calibration as cal
    from viscogym.utils.validation import UsageError
    from viscogym.simulation import load_scene
    from viscogym.simulation.rates import save_rates
    from viscogym.utils.tables import format_table

    for name, value, low in (("--c0", args.c0, 2), ("--sigma", args.sigma, 2)):
        if not low <= value <= 201:
            raise UsageError(f"{name} = {value}: allowed 2 .. 201 nodes")
    steps = cal.CALIBRATION_STEPS if args.steps is None else args.steps
    if not 16 <= steps <= 8192:
        raise UsageError(f"--steps = {steps}: allowed 16 .. 8192")
    if not str(args.out).endswith(".json"):
        raise UsageError(f"--out = {args.out}: expected a .json file")
    files.output_file(args.out, "--out")          # before the calibration's minutes of work
    scene = load_scene(args.scene, args.overrides)
    c0_nodes, sigma_nodes = np.linspace(-1.0, 1.0, args.c0), np.linspace(0.0, 4.0, args.sigma)
    print(f"calibrating {args.scene} (N = {scene.flagellum.beads}): {args.c0} x {args.sigma} nodes, "
          f"{cal.CALIBRATION_ANGLES} swimmers each, {cal.CALIBRATION_BEATS} beats at {steps} steps per beat",
          flush=True)

    def progress(j, sigma, seconds):
        print(f"  log10 Sp^4_eff = {sigma:5.2f}  ({j + 1}/{len(sigma_nodes)}, {seconds:.1f} s)", flush=True)

    values = cal.calibrate(scene, c0_nodes, sigma_nodes, steps=steps, progress=progress)
    prov = cal.provenance(str(args.scene), steps, cal.CALIBRATION_BEATS, cal.CALIBRATION_TRANSIENT,
                          cal.CALIBRATION_ALPHA, cal.CALIBRATION_ANGLES, values["wall_s"])
    save_rates(args.out, c0_nodes, sigma_nodes, values, scene, prov)
    mid = int(np.argmin(np.abs(c0_nodes)))
    rows = [{"sigma": s, "omega1": values["omega1"][j, mid], "speed": values["speed"][j, mid],
             "omega0": values["omega0"][j, -1], "drift": values["drift"][j, -1]} for j, s in enumerate(sigma_nodes)]
    print(format_table(rows, [("sigma", "log10 Sp^4_eff", ".2f"), ("omega1", "Omega1 tau (C0 = 0)", ".5f"),
                              ("speed", "v tau/L (C0 = 0)", ".5f"), ("omega0", "Omega0 tau (C0 L = 1)", ".5f"),
                              ("drift", "drift rad (C0 L = 1)", ".4f")]))
    print(f"wrote {args.out} ({values['wall_s']:.0f} s)")
    return 0
