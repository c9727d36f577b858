"""``smoke``: a tiny sweep that exercises ``viscogym reproduce`` itself; not a result of the paper.

24 start angles, one point each, N = 12 beads, 512 beats at alpha = 0.01, BDF2 (BDF3, the default
since 0.2.0, would halve the time), so the sweep streams its results for a few seconds once the
workers are up and a killed run is caught in the middle of it (measured: 11 s for the whole command
with 2 workers on a loaded machine, 5.1 s on a quiet one, 2026-12-25 06:09, load 0.1; the fault
test's start-up kill therefore waits at most until the first result); the weak gradient keeps the
turn within the fit window below 0.15 rad, where Omega is meaningful). Its
one check is only that the cosine fit gives Omega1 > 0. It is not in the default set (run it by name): the
fault-injection tests kill and resume it.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .common import Check, Config, Figure, comoving, fit_cosine, label_omega_theta, pyplot, save, write_csv

ANGLES, BEADS, BEATS, ALPHA = 24, 12, 512, 0.01


def smoke_points(cfg: Config) -> list[dict]:
    return [{"task": "angles", "n": BEADS, "thetas": [-math.pi + 2.0 * math.pi * i / ANGLES], "beats": BEATS,
             "transient": 1, "over": comoving(ALPHA, **{"integrator.order": 2})} for i in range(ANGLES)]


def smoke_make(cfg, points, results, out: Path) -> list[Check]:
    plt = pyplot()
    theta = np.array([r["theta_mid"][0] for r in results])
    omega = np.array([r["omega"][0] for r in results])
    omega1 = fit_cosine(theta, omega, ALPHA)
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    th = np.linspace(-math.pi, math.pi, 200)
    ax.plot(theta, omega, "o", ms=4, color="tab:red", label="simulation")
    ax.plot(th, omega1 * ALPHA * np.cos(th), "k--", lw=1.1)
    label_omega_theta(ax, "Omega1 alpha cos(theta)", f"smoke test of the sweep (N = {BEADS}, {BEATS} beats)")
    save(fig, out / "smoke.png", cfg)
    write_csv(out / "smoke.csv", [{"theta0": p["thetas"][0], "theta_mid": float(t), "omega_tau": float(w)}
                                  for p, t, w in zip(points, theta, omega)])
    return [Check("smoke", "Omega1 tau of the smoke grid (tests the machinery)", "Omega1 > 0", f"{omega1:.12g}",
                  "sign", omega1 > 0.0, f"{ANGLES} angles, N = {BEADS}, {BEATS} beats")]


FIGURE = Figure("smoke", "tiny sweep testing the machinery (not a paper result, not in the default set)",
                smoke_points, smoke_make)
