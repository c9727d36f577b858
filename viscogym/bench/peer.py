"""``viscogym bench peer``: the same flagellum in PyElastica, the simulator a user would pick instead.

PyElastica (``pip install "viscogym[peer]"``) integrates a Cosserat rod explicitly (position
Verlet, inertia included). It is given the flagellum of the ``paper-symmetric`` scene at N beads
(N - 1 elements, N nodes): length L, bending rigidity kappa = xi_perp omega L^4 / Sp^4, the
scene's bead mass per length and bond stiffness (a circular cross-section of radius
r = 2 sqrt(stiffness b) has viscogym's stretch stiffness k b = kappa / (stiffness b)), the travelling
wave of rest curvature C(s, t) = C0 + Ac sin(q s - omega t) from the head (s = 0), and viscogym's
resistive-force drag at the nodes, -(eta / eta0) b [xi_par (v.t) t + xi_perp (v - (v.t) t)], in the
comoving field eta / eta0 = 1 + alpha (r - r_cm) . y. Its step is the largest its explicit scheme
allows, 0.8 x 2 / omega_r, omega_r = sqrt(G A / (rho I)) the fastest mode (the shear-rotation of an
element; bending and stretch waves are slower here). viscogym runs its default (the implicit
integrator, BDF3) on the same scene.

Both start as a straight rod at rest along +x (head at +x) and are post-processed alike: the
polarity P = r_head - r_tail sampled 32 times per beat and averaged per beat; Omega = the slope of
that angle against time after ``transient`` beats (least squares), Omega1 = Omega / (alpha cos theta)
at the window's middle (the symmetric beat has Omega0 = 0); the speed = the mean distance between
the centres at successive beat ends over the same beats (``viscogym measure``'s fits). Beats/s is
the wall time of the stepping (each simulator compiled first, on a short run).
"""
from __future__ import annotations

import json
import math
import os
import time

import numpy as np

from viscogym.analysis import fits
from viscogym.simulation import Swimmers, load_scene
from viscogym.utils.tables import format_table

SAMPLES_PER_BEAT = 32
STEP_SAFETY = 0.8


class PeerUnavailable(RuntimeError):
    """PyElastica is not installed."""


def peer_scene(beads: int):
    """The scene both simulators run: the paper's symmetric beat in its comoving gradient, N = beads."""
    return load_scene("paper-symmetric", {"flagellum.beads": beads, "integrator.kind": "implicit",
                                          "run.samples_per_beat": SAMPLES_PER_BEAT})


def rates(theta: np.ndarray, com: np.ndarray, alpha: float, transient: int) -> dict:
    """Omega1 and speed (per tau) from polarity samples theta (K,) and centres com (K, 2), 32 per
    beat, as ``viscogym measure`` fits them (:mod:`viscogym.analysis.fits`)."""
    omega, theta_mid = fits.rotation_rate(fits.beat_average(theta, SAMPLES_PER_BEAT), transient)
    speed = fits.swimming_speed(com, SAMPLES_PER_BEAT, transient)
    return {"omega1": float(omega / (alpha * math.cos(theta_mid))), "speed": float(speed)}


def run_viscogym(beads: int, beats: int, transient: int) -> dict:
    scene = peer_scene(beads)
    sw = Swimmers(scene)
    sw.warm_up()
    sw.reset([0.0], [[0.0, 0.0]])
    t0 = time.perf_counter()
    samples = sw.advance(beats, warn_substeps=False)
    wall = time.perf_counter() - t0
    out = rates(np.unwrap(samples.theta[0]), samples.com[0], scene.field.alpha, transient)
    return {**out, "beats_per_s": beats / wall, "steps_per_beat": sw.steps_per_beat,
            "integrator": f"viscogym, implicit BDF{scene.bdf_order}", "substeps": int(sw.substeps[0])}


def _pyelastica():
    try:
        import elastica
    except ImportError as err:
        raise PeerUnavailable("viscogym bench peer needs PyElastica: pip install \"viscogym[peer]\"") from err
    return elastica


def _drag_kernel():
    from viscogym.physics.jit import kernel

    @kernel
    def drag(x, v, tangents, f, xi_perp, xi_par, alpha, b):
        """Resistive-force drag at the nodes (added to f), tangents averaged from the elements'."""
        n = x.shape[1]
        ycm = 0.0
        for i in range(n):
            ycm += x[1, i]
        ycm /= n
        for i in range(n):
            j0, j1 = max(i - 1, 0), min(i, n - 2)
            tx = tangents[0, j0] + tangents[0, j1]
            ty = tangents[1, j0] + tangents[1, j1]
            norm = math.sqrt(tx * tx + ty * ty)
            tx /= norm
            ty /= norm
            eta = 1.0 + alpha * (x[1, i] - ycm)
            vt = v[0, i] * tx + v[1, i] * ty
            f[0, i] -= eta * b * (xi_par * vt * tx + xi_perp * (v[0, i] - vt * tx))
            f[1, i] -= eta * b * (xi_par * vt * ty + xi_perp * (v[1, i] - vt * ty))
    return drag


def pyelastica_rod(scene) -> dict:
    """The Cosserat rod's parameters for the flagellum of ``scene`` (see the module docstring)."""
    f = scene.flagellum
    n_el = f.beads - 1
    b = 1.0 / n_el
    omega = 2.0 * math.pi
    kappa = omega / f.sp4
    radius = 2.0 * math.sqrt(f.stiffness * b)
    area, inertia = math.pi * radius**2, math.pi * radius**4 / 4.0
    youngs = kappa / inertia
    density = f.mass / area                  # mass per length: the bead mass m / b
    shear = youngs / 3.0                     # Poisson ratio 1/2 (PyElastica's default)
    omega_r = math.sqrt(shear * area / (density * inertia))
    steps = SAMPLES_PER_BEAT * math.ceil(omega_r / (STEP_SAFETY * 2.0) / SAMPLES_PER_BEAT)
    return {"n_elements": n_el, "b": b, "omega": omega, "radius": radius, "youngs": youngs, "shear": shear,
            "density": density, "steps_per_beat": steps}


def run_pyelastica(beads: int, beats: int, transient: int) -> dict:
    ea = _pyelastica()
    scene = peer_scene(beads)
    f, alpha = scene.flagellum, scene.field.alpha
    p = pyelastica_rod(scene)
    drag = _drag_kernel()
    s_inner = np.arange(1, p["n_elements"]) * p["b"]
    q = 2.0 * math.pi / f.wavelength

    class ActiveDrag(ea.NoForces):
        """The beat (the rest curvature at this time) and the drag, once per step."""

        def apply_forces(self, system, time=0.0):
            system.rest_kappa[0, :] = f.c0 + f.amplitude * np.sin(q * s_inner - p["omega"] * time)
            drag(system.position_collection, system.velocity_collection, system.tangents, system.external_forces,
                 1.0, 1.0 / f.friction_ratio, alpha, p["b"])

    class Simulation(ea.BaseSystemCollection, ea.Forcing):
        pass

    def build():
        sim = Simulation()
        rod = ea.CosseratRod.straight_rod(p["n_elements"], np.array([0.5, 0.0, 0.0]), np.array([-1.0, 0.0, 0.0]),
                                          np.array([0.0, 0.0, 1.0]), 1.0, p["radius"], p["density"],
                                          youngs_modulus=p["youngs"], shear_modulus=p["shear"])
        sim.append(rod)
        sim.add_forcing_to(rod).using(ActiveDrag)
        sim.finalize()
        return sim, rod

    stepper = ea.PositionVerlet()
    dt = 1.0 / p["steps_per_beat"]
    sim, _ = build()                           # compile on a short run
    t = 0.0
    for _ in range(10):
        t = stepper.step(sim, t, dt)
    sim, rod = build()
    per_sample = p["steps_per_beat"] // SAMPLES_PER_BEAT
    theta, com = [], []
    t = 0.0
    t0 = time.perf_counter()
    for _ in range(beats * SAMPLES_PER_BEAT):
        for _ in range(per_sample):
            t = stepper.step(sim, t, dt)
        x = rod.position_collection
        if not np.all(np.isfinite(x)):
            raise RuntimeError(f"PyElastica diverged at t = {t:.3f} tau (dt = {dt:.3g} tau)")
        theta.append(math.atan2(x[1, 0] - x[1, -1], x[0, 0] - x[0, -1]))
        com.append(x[:2].mean(axis=1))
    wall = time.perf_counter() - t0
    out = rates(np.unwrap(np.array(theta)), np.array(com), alpha, transient)
    return {**out, "beats_per_s": beats / wall, "steps_per_beat": p["steps_per_beat"],
            "integrator": "PyElastica, position Verlet (explicit)"}


def run(quick: bool = False, as_json: bool = False, beads: int | None = None) -> int:
    beads = beads or (10 if quick else 30)
    beats, transient = (3, 1) if quick else (5, 2)
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    try:
        peer = run_pyelastica(beads, beats, transient)
    except PeerUnavailable as err:
        print(f"viscogym bench peer: {err}")
        return 2
    ours = run_viscogym(beads, beats, transient)
    rows = [ours, peer]
    for r in rows:
        r["speedup"] = r["beats_per_s"] / peer["beats_per_s"]
    if as_json:
        print(json.dumps({"beads": beads, "beats": beats, "transient": transient, "rows": rows}))
        return 0
    print(format_table(rows, [("integrator", "simulator", None), ("steps_per_beat", "steps/beat", "d"),
                              ("omega1", "Omega1 tau", ".5f"), ("speed", "speed L/tau", ".5f"),
                              ("beats_per_s", "beats/s", ".4g"), ("speedup", "vs PyElastica", ".0f")],
                       title=f"The paper's symmetric beat, N = {beads}, comoving alpha = 0.4, {beats} beats "
                             f"(rates after {transient}); one process, load average {load:.2f} at the start"))
    return 0
