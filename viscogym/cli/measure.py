"""``viscogym measure SCENE``: run a scene and report Omega, Omega1, speed and amplitude."""
from __future__ import annotations

import argparse
import json

HELP = "run a scene and report rotation rate, Omega1, speed and amplitude"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("scene", help="scene file, or the name of a shipped scene (see `viscogym scenes`)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="SECTION.KEY=VALUE",
                   help="override a scene value, e.g. --set run.beats=20 (repeatable; TOML values)")
    p.add_argument("--json", action="store_true",
                   help="print one JSON object with the keys omega_tau, omega1_tau, speed, amplitude, "
                        "beats, wall_s and the error estimates omega_tau_err, omega1_tau_err, speed_err "
                        "(null where undefined)")
    p.add_argument("--no-error", action="store_true",
                   help="skip the error estimate (a second run at twice the steps per beat, 2x the cost)")


def run(args: argparse.Namespace) -> int:
    from viscogym.analysis.measure import ERROR_KEYS, KEYS, measure, resolution_error, rotational_diffusion_error
    from viscogym.simulation import load_scene
    from viscogym.utils.validation import UsageError

    scene = load_scene(args.scene, args.overrides)
    run_ = scene.run
    if run_.beats < run_.transient + 2:
        raise UsageError(f"run.beats = {run_.beats}, run.transient = {run_.transient}: a fit needs "
                         f"run.beats >= run.transient + 2 = {run_.transient + 2} (two beats after the transient)")
    result = measure(scene)
    errors = {} if args.no_error else resolution_error(scene, result)
    if args.json:
        keys = KEYS + ("rotational_diffusion",) + ERROR_KEYS
        print(json.dumps({k: {**result, **errors}[k] for k in keys if k in {**result, **errors}}))
        return 0
    f, fld = scene.flagellum, scene.field
    field = fld.kind if fld.kind in ("uniform", "grid") else f"{fld.kind}, alpha = {fld.alpha:g}"
    print(f"scene {args.scene}: N = {f.beads}, C0 L = {f.c0:g}, Sp^4 = {f.sp4:g}, field {field}, "
          f"integrator {scene.integrator.kind}")
    def err(key):
        e = errors.get(key + "_err")
        return "" if e is None else f" (+- {e:.2g} from the time step)"

    rows = [
        ("Omega tau", result["omega_tau"], f"rotation rate, fitted after {scene.run.transient} transient beats"
                                           + err("omega_tau")),
        ("Omega1 tau", result["omega1_tau"], "Omega / (alpha cos theta)" + err("omega1_tau")),
        ("speed", result["speed"], "L / tau" + err("speed")),
        ("amplitude", result["amplitude"], "A_b / L"),
        *([("D_r", result["rotational_diffusion"], f"1 / tau, measured (set: {scene.noise.rotational_diffusion:g}; "
                  f"+- {rotational_diffusion_error(scene.run.beats - scene.run.transient):.0%})")]
          if "rotational_diffusion" in result else []),
        ("beats", result["beats"], "simulated"),
        ("wall", result["wall_s"], "seconds of simulation, compile excluded"),
    ]
    for name, value, note in rows:
        text = "-" if value is None else (f"{value:d}" if isinstance(value, int) else f"{value:.6g}")
        print(f"  {name:<11} {text:>12}   {note}")
    return 0
