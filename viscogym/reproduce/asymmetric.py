"""Asymmetric beat (C0 != 0): shifted Omega(theta), fixed points, phase diagram, trajectories, pitch.

Omega0 is always measured in a uniform field (alpha = 0); Omega1 alpha is the amplitude of the
cosine in a fit Omega0' + Omega1 alpha cos(theta) + B sin(theta) to Omega(theta) at the same C0 and
alpha. C0 L < 0 turns anticlockwise (Omega0 > 0).
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from viscogym.analysis import theory
from viscogym.utils.angles import wrap
from .common import (ALPHA, C0_STRAIGHT, C0_TROCHOID, THEORY_STYLE, TRANSIENT, Check, Config, Figure,
                     angles_point, colors, comoving, crossings, fit_cosine, fit_offset_cosine, interp, label_omega_theta, long_point,
                     omega0_point, periodic_roots, pyplot, save, write_csv)

K_OMEGA0 = 0.3215      # Omega0 tau per unit (-C0 L), measured at N = 50; only places grid points
OMEGA1_GUESS = 0.022   # Omega1 tau, only places grid points


def grid_point(cfg: Config, c0: float, alpha: float, k: int | None = None) -> dict:
    """Omega(theta) on the start-angle grid at (C0, alpha)."""
    thetas = cfg.angles() if k is None else cfg.angles(k, k)
    return angles_point(cfg, thetas, comoving(alpha, **{"flagellum.c0": float(c0)}))


def split_fit(res: dict) -> tuple[float, float, float]:
    return fit_offset_cosine(res["theta_mid"], res["omega"])


# ------------------------------------------------------------------------------------------- Omega(theta; C0)
def _c0s(cfg):
    return cfg.pick((-0.0628, -0.0314, -0.0157, 0.0, 0.0157, 0.0314, 0.0628), (-0.0628, -0.0157, 0.0, 0.0157))


def c0_points(cfg: Config):
    return [p for c in _c0s(cfg) for p in (grid_point(cfg, c, ALPHA), omega0_point(cfg, c))]


def c0_make(cfg, points, results, out: Path):
    plt = pyplot()
    c0s = _c0s(cfg)
    grids, zeros = results[0::2], results[1::2]
    i0 = c0s.index(0.0)
    omega1 = fit_cosine(grids[i0]["theta_mid"], grids[i0]["omega"], ALPHA)
    fig, ax = plt.subplots(figsize=(9.5, 4.8))
    th = np.linspace(-math.pi, math.pi, 200)
    rows, dev0, dev1 = [], 0.0, 0.0
    w0s = []
    for c, g, z, col in zip(c0s, grids, zeros, colors(len(c0s))):
        w0 = z["omega"][0]
        w0s.append(w0)
        f0, a, b = split_fit(g)
        dev0 = max(dev0, abs(f0 - w0) / (omega1 * ALPHA))
        dev1 = max(dev1, abs(a / (omega1 * ALPHA) - 1.0))
        t = wrap(g["theta_mid"])
        order = np.argsort(t)
        ax.plot(t[order], np.asarray(g["omega"])[order], "o", ms=4, color=col, label=f"C0 L = {c:g}")
        ax.plot(th, theory.omega_theta(th, w0, omega1, ALPHA), color=col, ls="--", lw=1.1)
        for ti, wi in zip(t, g["omega"]):
            rows.append({"c0_l": c, "theta_mid": float(ti), "omega_tau": wi, "omega0_tau_uniform": w0,
                         "theory_omega_tau": float(theory.omega_theta(ti, w0, omega1, ALPHA)),
                         "fit_omega0": f0, "fit_omega1_alpha": a, "fit_sin": b})
    label_omega_theta(ax, "Omega0 (alpha = 0) + Omega1 alpha cos(theta)",
                      f"Rotation rate with spontaneous curvature (alpha = {ALPHA})")
    save(fig, out / "omega-theta-c0.png", cfg)
    write_csv(out / "omega-theta-c0.csv", rows)
    neg = [w for c, w in zip(c0s, w0s) if c < 0]
    pos = [w for c, w in zip(c0s, w0s) if c > 0]
    sign_ok = all(w > 0 for w in neg) and all(w < 0 for w in pos)
    return [
        Check("omega-theta-c0", "sign of Omega0 (alpha = 0)", "C0 < 0: Omega0 > 0 (anticlockwise)",
              ", ".join(f"C0 L {c:g}: {w:+.5f}" for c, w in zip(c0s, w0s) if c in (min(c0s), max(c0s))),
              "signs", sign_ok),
        Check("omega-theta-c0", "superposition: fitted offset vs Omega0 measured at alpha = 0",
              "Omega = Omega0 + Omega1 alpha cos(theta)", f"max |diff| = {dev0:.1%} of Omega1 alpha", "5 %", dev0 < 0.05),
        Check("omega-theta-c0", "superposition: cosine amplitude vs C0 = 0", "curve shifts, Omega1 unchanged",
              f"max change {dev1:.1%}", "5 %", dev1 < 0.05, f"|C0 L| <= {max(abs(c) for c in c0s):g}"),
    ]


# ------------------------------------------------------------------------------------------- fixed points
def _fp_c0s(cfg):
    ratios = cfg.pick(np.linspace(-0.8, 0.8, 9), np.array([-0.6, 0.0, 0.6]))
    return [round(float(-r * OMEGA1_GUESS * ALPHA / K_OMEGA0), 5) + 0.0 for r in ratios]


FP_STARTS = (0.0, math.pi / 2.0, math.pi)   # all on the side of the stable point (sin theta* > 0)


def fixed_points_points(cfg: Config):
    pts = []
    for c in _fp_c0s(cfg):
        pts += [omega0_point(cfg, c), grid_point(cfg, c, ALPHA)]
        pts += [long_point(cfg, s, cfg.pick(1500, 1000), comoving(ALPHA, **{"flagellum.c0": c}),
                           stop_converged=3e-5, window=100) for s in FP_STARTS]
    return pts


def fixed_points_make(cfg, points, results, out: Path):
    plt = pyplot()
    c0s = _fp_c0s(cfg)
    per = 2 + len(FP_STARTS)
    rows = []
    worst_s = worst_u = spread = 0.0
    converged = True
    for i, c in enumerate(c0s):
        z, g, *runs = results[i * per:(i + 1) * per]
        w0 = z["omega"][0]
        _, w1a, _ = split_fit(g)
        x = w0 / w1a
        fp = theory.fixed_points(w0, w1a, 1.0)
        finals = [float(wrap(np.mean(r["theta"][-10:]))) for r in runs]
        ok = all(r["state"] == "fixed" for r in runs)
        converged &= ok
        stable_sim = float(wrap(np.angle(np.mean(np.exp(1j * np.array(finals))))))
        spread = max(spread, max(abs(wrap(f - stable_sim)) for f in finals))
        roots = periodic_roots(g["theta_mid"], g["omega"])
        unstable_sim = [t for t, s in roots if s > 0]
        stable_grid = [t for t, s in roots if s < 0]
        u = unstable_sim[0] if unstable_sim else None
        if fp.exists:
            worst_s = max(worst_s, abs(wrap(stable_sim - fp.stable)))
            if u is not None:
                worst_u = max(worst_u, abs(wrap(u - fp.unstable)))
        rows.append({"c0_l": c, "omega0_tau": w0, "omega1_alpha_tau": w1a, "omega0_over_omega1_alpha": x,
                     "stable_sim_long_runs": stable_sim, "stable_sim_omega_zero": stable_grid[0] if stable_grid else None,
                     "unstable_sim_omega_zero": u, "stable_theory": fp.stable, "unstable_theory": fp.unstable,
                     "long_runs_converged": ok, "beats": max(r["beats"] for r in runs)})
    xs = np.array([r["omega0_over_omega1_alpha"] for r in rows])
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    xx = np.linspace(-0.999, 0.999, 300)
    ax.plot(xx, np.arccos(-xx), **{**THEORY_STYLE, "ls": ":"}, label="theory: theta* = +- arccos(-Omega0 / Omega1 alpha)")
    ax.plot(xx, -np.arccos(-xx), **{**THEORY_STYLE, "ls": ":"})
    ax.plot(xs, [r["stable_sim_long_runs"] for r in rows], "o", color="tab:blue", ms=7,
            label=f"stable: long runs from {len(FP_STARTS)} start angles")
    ax.plot(xs, [r["unstable_sim_omega_zero"] for r in rows], "s", color="tab:red", ms=6,
            label="unstable: zero of the measured Omega(theta), rising")
    ax.set_xlabel("Omega0 / (Omega1 alpha)")
    ax.set_ylabel("fixed point theta* (rad)")
    ax.set_title(f"Fixed points of the orientation (alpha = {ALPHA})")
    ax.legend(fontsize=8, loc="upper left")
    save(fig, out / "fixed-points.png", cfg)
    write_csv(out / "fixed-points.csv", rows)
    return [
        Check("fixed-points", "stable fixed point (long runs) vs arccos(-Omega0/(Omega1 alpha))",
              "cos(theta*) = -Omega0 / (Omega1 alpha), stable", f"max |dtheta| = {worst_s:.3f} rad", "0.1 rad",
              worst_s < 0.1 and converged,
              f"{len(c0s)} curvatures, Omega0/(Omega1 alpha) {xs.min():.2f}..{xs.max():.2f}; all runs converged: {converged}, "
              f"start-angle spread {spread:.1e} rad"),
        Check("fixed-points", "unstable fixed point (zero of Omega(theta)) vs -arccos(...)", "unstable branch",
              f"max |dtheta| = {worst_u:.3f} rad", "0.1 rad", worst_u < 0.1),
    ]


# ------------------------------------------------------------------------------------------- phase diagram
def _pd_grid(cfg):
    c0s = cfg.pick((-0.01, -0.02, -0.03, -0.045, -0.06, -0.08), (-0.01, -0.03, -0.08))
    alphas = cfg.pick((0.2, 0.4, 0.6, 0.8, 1.0, 1.2), (0.2, 0.6, 1.0))
    return [(c, a) for c in c0s for a in alphas], c0s


def phase_points(cfg: Config):
    grid, c0s = _pd_grid(cfg)
    pts = [omega0_point(cfg, c) for c in c0s]
    for c, a in grid:
        pts.append(grid_point(cfg, c, a, k=cfg.pick(12, 8)))
        pts.append(long_point(cfg, 0.0, cfg.pick(3000, 1500), comoving(a, **{"flagellum.c0": c}),
                              stop_windings=1.0, stop_converged=1e-4, window=100))
    return pts


def phase_make(cfg, points, results, out: Path):
    plt = pyplot()
    grid, c0s = _pd_grid(cfg)
    zeros = dict(zip(c0s, results[:len(c0s)]))
    rest = results[len(c0s):]
    rows = []
    for (c, a), g, run in zip(grid, rest[0::2], rest[1::2]):
        z = zeros[c]
        w0, v = z["omega"][0], z["speed"][0]
        _, w1a, _ = split_fit(g)
        predicted = "trochoid" if abs(w0) > abs(w1a) else "straight"
        sim = {"rotating": "trochoid", "fixed": "straight"}.get(run["state"], "undecided")
        rows.append({"c0_l": c, "alpha": a, "omega0_L_over_v": abs(w0) / v, "omega1_alpha_L_over_v": abs(w1a) / v,
                     "ratio": abs(w0) / abs(w1a), "theory": predicted, "simulation": sim, "beats": run["beats"]})
    fig, ax = plt.subplots(figsize=(6.4, 5.2))
    style = {"straight": ("o", "tab:blue", "straight (fixed point reached)"),
             "trochoid": ("^", "tab:red", "trochoid-like (keeps turning)"),
             "undecided": ("x", "0.4", "undecided within the run")}
    for kind, (m, col, lab) in style.items():
        sel = [r for r in rows if r["simulation"] == kind]
        if sel:
            ax.plot([r["omega0_L_over_v"] for r in sel], [r["omega1_alpha_L_over_v"] for r in sel], m, color=col,
                    ms=8, label=lab, ls="none")
    top = 1.1 * max(max(r["omega0_L_over_v"] for r in rows), max(r["omega1_alpha_L_over_v"] for r in rows))
    ax.plot([0, top], [0, top], **THEORY_STYLE, label="theory: |Omega0| = |Omega1 alpha|")
    ax.text(0.7 * top, 0.25 * top, "trochoid-like", color="tab:red", ha="center")
    ax.text(0.25 * top, 0.8 * top, "straight", color="tab:blue", ha="center")
    ax.set_xlim(0, top)
    ax.set_ylim(0, 1.3 * top)
    ax.set_xlabel("|Omega0| L / v")
    ax.set_ylabel("|Omega1 alpha| L / v")
    ax.set_title("Phase diagram of trajectory types")
    ax.legend(fontsize=8, loc="upper right", framealpha=0.95)
    save(fig, out / "phase-diagram.png", cfg)
    write_csv(out / "phase-diagram.csv", rows)
    decided = [r for r in rows if r["simulation"] != "undecided"]
    agree = sum(r["simulation"] == r["theory"] for r in decided)
    closest = min(abs(r["ratio"] - 1.0) for r in rows)
    return [Check("phase-diagram", "trajectory type vs the separatrix |Omega0| = |Omega1 alpha|",
                  "straight below, trochoid above", f"{agree} / {len(decided)} agree, {len(rows) - len(decided)} undecided",
                  "all decided points", agree == len(decided) and len(decided) >= 0.8 * len(rows),
                  f"{len(rows)} points; closest to the line: |ratio - 1| = {closest:.2f}")]


# ------------------------------------------------------------------------------------------- trajectories
def trajectory_points(cfg: Config):
    pts = []
    for c in (C0_STRAIGHT, C0_TROCHOID):
        pts += [omega0_point(cfg, c), grid_point(cfg, c, ALPHA),
                long_point(cfg, 0.0, cfg.pick(1500, 800), comoving(ALPHA, **{"flagellum.c0": c}), com=True)]
    return pts


def cycles(run: dict) -> dict:
    """Per-cycle drift of a rotating run: cycles between the times the beat-averaged theta passes
    theta[transient] + 2 pi k; returns mean dx, dy and period (beats), and the count."""
    th = np.asarray(run["theta"])
    cr = [float(TRANSIENT)] + crossings(th, th[TRANSIENT], TRANSIENT)
    if len(cr) < 2:
        return {"count": 0}
    xs = [interp(run["com_x"], c) for c in cr]
    ys = [interp(run["com_y"], c) for c in cr]
    dx, dy, per = np.diff(xs), np.diff(ys), np.diff(cr)
    return {"count": len(dx), "dx": float(dx.mean()), "dy": float(dy.mean()), "period": float(per.mean())}


def trajectory_make(cfg, points, results, out: Path):
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.8))
    rows, checks = [], []
    for k, (c, ax) in enumerate(zip((C0_STRAIGHT, C0_TROCHOID), axes)):
        z, g, run = results[3 * k:3 * k + 3]
        w0, v = z["omega"][0], z["speed"][0]
        _, w1a, _ = split_fit(g)
        th = np.asarray(run["theta"])
        cx, cy = np.asarray(run["com_x"]), np.asarray(run["com_y"])
        t_end = len(th) - 1 - TRANSIENT
        ts, xs, ys, thp = theory.spp_trajectory(w0, w1a, 1.0, v, th[TRANSIENT], t_end, 0.5)
        xs, ys = xs + cx[TRANSIENT], ys + cy[TRANSIENT]
        ax.plot(cx, cy, color="tab:red", lw=1.6, label="simulation (centre of mass, beat-averaged)")
        ax.plot(xs, ys, **THEORY_STYLE, label="SPP model (measured Omega0, Omega1 alpha, v)")
        ax.plot(cx[0], cy[0], "ko", ms=4)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("x / L")
        ax.set_ylabel("y / L  (gradient along +y)")
        fp = theory.fixed_points(w0, w1a, 1.0)
        if fp.exists:
            final = float(wrap(np.mean(th[-10:])))
            d = abs(wrap(final - fp.stable))
            ax.set_title(f"C0 L = {c}: stable fixed point, theta* = {fp.stable:.3f} (theory), {final:.3f} (sim)", fontsize=9)
            checks.append(Check("trajectories", f"C0 L = {c}: straight path at the stable fixed point", "straight, cos theta* = -Omega0/(Omega1 alpha)",
                                f"theta(end) = {final:.3f}, theory {fp.stable:.3f}", "0.1 rad", d < 0.1,
                                f"Omega0/(Omega1 alpha) = {w0 / w1a:.3f}, {len(th)} beats"))
        else:
            cyc = cycles(run)
            period = theory.cycle_period(w0, w1a, 1.0)
            p_exact = theory.pitch_exact(v, w0, w1a, 1.0)
            ok = cyc["count"] >= 1
            ax.set_title(f"C0 L = {c}: no fixed point, drifting circles", fontsize=9)
            if ok:
                checks.append(Check("trajectories", f"C0 L = {c}: drift perpendicular to the gradient", "Delta y = 0 per cycle",
                                    f"|dy/dx| = {abs(cyc['dy'] / cyc['dx']):.3f}", "< 0.1", abs(cyc["dy"] / cyc["dx"]) < 0.1,
                                    f"{cyc['count']} cycles, drift dx = {cyc['dx']:+.3f} L per cycle (exact SPP {p_exact:+.3f})"))
                checks.append(Check("trajectories", f"C0 L = {c}: cycle period", "2 pi / sqrt(Omega0^2 - (Omega1 alpha)^2)",
                                    f"{cyc['period']:.1f} tau vs {period:.1f} tau", "5 %", abs(cyc["period"] / period - 1) < 0.05))
            else:
                checks.append(Check("trajectories", f"C0 L = {c}: drifting circles", "trochoid-like", "no full cycle in the run",
                                    "1 cycle", False))
        ax.legend(fontsize=7, loc="best")
        for i in range(len(th)):
            rows.append({"c0_l": c, "t_tau": i + 0.5, "x_sim": float(cx[i]), "y_sim": float(cy[i]), "theta_sim": float(th[i]),
                         "x_spp": float(np.interp(i + 0.5 - TRANSIENT - 0.5, ts, xs)) if i >= TRANSIENT else None,
                         "y_spp": float(np.interp(i + 0.5 - TRANSIENT - 0.5, ts, ys)) if i >= TRANSIENT else None})
    save(fig, out / "trajectories.png", cfg)
    write_csv(out / "trajectories.csv", rows)
    return checks


# ------------------------------------------------------------------------------------------- pitch
def _pitch_alphas(cfg):
    return cfg.pick((0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8), (0.2, 0.5, 0.8))


def pitch_points(cfg: Config):
    pts = [omega0_point(cfg, C0_TROCHOID)]
    for a in _pitch_alphas(cfg):
        pts.append(grid_point(cfg, C0_TROCHOID, a))
        pts.append(long_point(cfg, 0.0, cfg.pick(6000, 3000), comoving(a, **{"flagellum.c0": C0_TROCHOID}), com=True,
                              stop_windings=cfg.pick(3.0, 2.0)))
    return pts


def pitch_make(cfg, points, results, out: Path):
    plt = pyplot()
    z = results[0]
    w0, v = z["omega"][0], z["speed"][0]
    rows = []
    for a, g, run in zip(_pitch_alphas(cfg), results[1::2], results[2::2]):
        _, w1a, _ = split_fit(g)
        eps = w1a / w0
        cyc = cycles(run)
        row = {"alpha": a, "c0_l": C0_TROCHOID, "epsilon": eps, "omega0_tau": w0, "speed": v, "cycles": cyc["count"]}
        if cyc["count"] and abs(eps) < 1:
            row.update({"pitch_sim": cyc["dx"], "dy_sim": cyc["dy"], "period_sim": cyc["period"],
                        "period_theory": theory.cycle_period(w0, w1a, 1.0),
                        "pitch_paper": theory.pitch(v, w0, w1a, 1.0), "pitch_exact": theory.pitch_exact(v, w0, w1a, 1.0)})
            for k in ("pitch_sim", "pitch_paper", "pitch_exact"):
                row[k.replace("pitch", "scaled")] = abs(w0) * abs(row[k]) / v
        rows.append(row)
    ok = [r for r in rows if "pitch_sim" in r]
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    e = np.linspace(0.0, 0.97, 200)
    ax.plot(e, np.pi * e / np.sqrt(1 - e**2), color="tab:blue", ls="--", label="paper: pi eps / sqrt(1 - eps^2)")
    ax.plot(e, [abs(theory.pitch_exact(1.0, 1.0, x, 1.0)) for x in e], color="k", lw=1.2,
            label="exact SPP: 2 pi (1/sqrt(1 - eps^2) - 1) / eps")
    ax.plot([r["epsilon"] for r in ok], [r["scaled_sim"] for r in ok], "o:", color="tab:red", ms=6,
            label=f"simulation (C0 L = {C0_TROCHOID}, alpha varied)")
    ax.set_xlabel("eps = Omega1 alpha / Omega0")
    ax.set_ylabel("Omega0 |P| / v")
    ax.set_title("Pitch of the drifting circles")
    ax.legend(fontsize=8)
    save(fig, out / "pitch.png", cfg)
    write_csv(out / "pitch.csv", rows)
    if not ok:
        return [Check("pitch", "pitch of the drifting circles", "theory", "no cycles measured", "", False)]
    # P(eps) is steep near eps = 1 (d ln P / d ln eps = 7 at eps = 0.9): compare where eps <= 0.8
    mid = [r for r in ok if r["epsilon"] <= 0.8] or ok
    dev_exact = max(abs(r["pitch_sim"] / r["pitch_exact"] - 1) for r in mid)
    dev_exact_all = max(abs(r["pitch_sim"] / r["pitch_exact"] - 1) for r in ok)
    small = [r for r in ok if r["epsilon"] <= 0.6]
    dev_paper = max(abs(r["pitch_sim"] / r["pitch_paper"] - 1) for r in small) if small else float("nan")
    dev_paper_all = max(abs(r["pitch_sim"] / r["pitch_paper"] - 1) for r in ok)
    signs = all(r["pitch_sim"] * r["pitch_exact"] > 0 for r in ok)
    return [
        Check("pitch", "pitch vs the exact SPP drift (theory.pitch_exact), eps <= 0.8", "SPP model", f"max deviation {dev_exact:.1%}",
              "5 %", dev_exact < 0.05 and signs,
              f"eps {min(r['epsilon'] for r in ok):.2f}..{max(r['epsilon'] for r in ok):.2f}, all: {dev_exact_all:.1%}; drift sign as predicted: {signs}"),
        Check("pitch", "pitch vs the paper's formula, eps <= 0.6", "agreement quite satisfactory", f"max deviation {dev_paper:.1%}",
              "15 %", dev_paper < 0.15, f"over the whole range: {dev_paper_all:.0%} (the formula is exact to first order in eps only)"),
    ]


FIGURES = [
    Figure("omega-theta-c0", "Omega(theta) for several C0", c0_points, c0_make),
    Figure("fixed-points", "fixed points against Omega0/(Omega1 alpha), with stability", fixed_points_points, fixed_points_make),
    Figure("phase-diagram", "straight vs trochoid-like trajectories", phase_points, phase_make),
    Figure("trajectories", "trajectories for C0 L = -0.0157 and -0.0628", trajectory_points, trajectory_make),
    Figure("pitch", "pitch of the drifting circles against Omega1 alpha / Omega0", pitch_points, pitch_make),
]
