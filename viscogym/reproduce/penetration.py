"""``penetration``: the paper's discussion claim on the depth y* in an absolute gradient, tested.

The claim: in a linear gradient eta = eta0 + G y the relative gradient alpha = L G / eta falls as the
swimmer climbs, until alpha = |Omega0 / Omega1|; that "uniquely determines the asymptotic y*",
eta(y*) = L G |Omega1 / Omega0|, and a small Omega0 (a small C0) goes deeper.

What is measured here: passive swimmers of the environments' flagellum (N = 30, Sp^4 = 100) from y = 0
(eta = eta0) in two gradients (alpha0 = L G / eta0 = 0.4 and 0.1), at three C0 and four start headings,
for 3000 beats with the calibrated orientation model (its paths agree with the chain to about 1 %
here; one chain path per gradient is run beside it as the check), against three predictions: the
paper's y* with the rates at eta0, y* with the rates at the local Sp^4 eta / eta0 (the calibration
table), and the depth that the SPP's conserved quantity sets (:func:`viscogym.analysis.theory.
penetration_invariant`): with constant rates, C = u^b cos(theta) + a u^(b+1) / (b + 1) is conserved
(u = eta / (L G) in L, a = Omega0 L / v, b = Omega1 L / v), so y* is a centre, not an attractor. A
swimmer orbits: it climbs to the depth of its level curve, u_max = (1 + b) / b u* for a start heading
up from far below (:func:`~viscogym.analysis.theory.penetration_depth`), turns back and returns. The
paper's y* bounds the excursion only when b = Omega1 L / v >> 1; this flagellum has b of about 0.15,
so it swims 7 to 8 times as deep (about its free circle's radius v / Omega0 above the zero of eta),
and then back below its start. The paper's second point holds: the depth grows as Omega0 falls.
Not in the default set (run it by name); about 15 s.
"""
from __future__ import annotations

import functools
import math
from functools import lru_cache
from pathlib import Path

import numpy as np

from viscogym.analysis import theory

from .common import Check, Figure, colors, pyplot, save, write_csv

GRADIENTS = (0.4, 0.1)
"""alpha0 = L G / eta0, the relative gradient at the start (y = 0)."""
C0S = (-0.005, -0.0157, -0.025)
"""C0 L: the paper's straight swimmer (-0.0157) and one weaker, one stronger curvature."""
HEADINGS = (math.pi / 2, math.pi / 4, 0.0, -math.pi / 2)
"""Start headings (rad from +x; pi/2 is up the gradient)."""
BEATS, EVERY = 3000, 10
CHAIN_BEATS = 1000
SIGMA0 = 2.0
"""log10 Sp^4 of the flagellum at eta0."""
SYNTHETIC_B = (0.1, 0.3, 1.0, 3.0, 10.0)
"""b = Omega1 L / v of constant-rate swimmers (u* = 10 L, start at u = 2.5 L heading up) integrated
directly: where the paper's picture holds (b >> 1) and where it does not."""


def _over(alpha0: float, c0: float, spp: bool) -> dict:
    over = {"field.kind": "linear", "field.alpha": float(alpha0), "flagellum.c0": float(c0),
            "noise.rotational_diffusion": 0.0}
    return {**over, "model.kind": "spp"} if spp else over


def penetration_points(cfg) -> list[dict]:
    points = [{"task": "path", "over": _over(a, c, True), "thetas": list(HEADINGS), "beats": BEATS, "every": EVERY}
              for a in GRADIENTS for c in C0S]
    points += [{"task": "path", "over": _over(a, C0S[1], False), "thetas": [HEADINGS[0]], "beats": CHAIN_BEATS,
                "every": EVERY} for a in GRADIENTS]
    return points


@lru_cache(maxsize=1)
def _table():
    from viscogym.simulation.rates import find_table, table_rates
    from viscogym.simulation.scene import load_scene

    scene = load_scene("viscotaxis", {"model.kind": "spp"})
    return table_rates(find_table(scene), scene)


def rates(c0: float, eta: float) -> tuple[float, float, float]:
    """(Omega0, Omega1, v) of the flagellum at C0 L = c0 and eta / eta0 = eta (the calibration table at
    Sp^4 eta / eta0, clamped to its range), rad / tau and L / tau."""
    from viscogym.physics.orientation import rates_at

    sigma = SIGMA0 + math.log10(max(eta, 1e-12))
    w0, w1, v, _ = rates_at(_table(), float(c0), float(sigma))
    return float(w0), float(w1), float(v)


@functools.lru_cache(maxsize=None)
def predictions(alpha0: float, c0: float, theta0: float) -> dict:
    """The depths (y, L) the three pictures predict for a start at y = 0 heading theta0 (computed once
    per start; the dict is shared, read it only)."""
    u0 = 1.0 / alpha0                                    # eta = eta0 (1 + alpha0 y) = alpha0 eta0 u / L
    w0, w1, v = rates(c0, 1.0)
    y_star_paper = abs(w1 / w0) - u0

    def mismatch(u):                                     # alpha(u) - |Omega0 / Omega1| at the local rates
        a0, a1, _ = rates(c0, alpha0 * u)
        return 1.0 / u - abs(a0 / a1)

    lo, hi = 1e-3, 1e6
    for _ in range(200):                                 # alpha falls with u, |Omega0 / Omega1| does not rise
        mid = math.sqrt(lo * hi)
        lo, hi = (mid, hi) if mismatch(mid) > 0.0 else (lo, mid)
    a, b = theory.penetration_ab(w0, w1, v)
    sign = 1.0 if w0 * w1 > 0 else -1.0
    depth = theory.penetration_depth(u0, theta0, sign * a, b) - u0 if math.sin(theta0) > 0 else float("nan")
    local = (theory.penetration_depth_local(u0, theta0, lambda u: rates(c0, alpha0 * u)) - u0
             if math.sin(theta0) > 0 else float("nan"))
    return {"y_star_paper": y_star_paper, "y_star_local": math.sqrt(lo * hi) - u0, "depth_invariant": depth,
            "depth_invariant_local": local, "a": a, "b": b}


def _synthetic() -> list[dict]:
    out = []
    for b in SYNTHETIC_B:
        a = b / 10.0                                     # u* = b / a = 10 L
        depth = theory.penetration_depth(2.5, math.pi / 2, a, b)
        tr = theory.spp_absolute_gradient(a, b, 2.5, math.pi / 2, t_end=2.0 * depth, dt=0.02)   # past the top
        out.append({"b": b, "u_star": b / a, "u_max": float(tr[:, 2].max()), "u_max_invariant": depth})
    return out


def penetration_make(cfg, points, results, out: Path) -> list[Check]:
    plt = pyplot()
    n_spp = len(GRADIENTS) * len(C0S)
    rows, checks = [], []
    fig, axes = plt.subplots(1, 3, figsize=(15.0, 4.6))
    cols = colors(len(C0S))
    styles = ("-", "--", ":", "-.")
    for gi, alpha0 in enumerate(GRADIENTS):
        ax = axes[gi]
        for ci, c0 in enumerate(C0S):
            res = results[gi * len(C0S) + ci]
            t = np.arange(len(res["y"][0])) * res["every"]
            for hi, theta0 in enumerate(HEADINGS):
                y = np.asarray(res["y"][hi])
                pred = predictions(alpha0, c0, theta0)
                ax.plot(t, y, styles[hi], color=cols[ci], lw=1.0,
                        label=f"C0 L = {c0:+.4f}" if hi == 0 else None)
                late = y[len(y) // 2:]
                rows.append({"alpha0": alpha0, "c0_L": c0, "theta0": theta0, "model": "spp", "beats": BEATS,
                             "y_max": float(y.max()), "y_min": float(y.min()), "y_late_min": float(late.min()),
                             "y_late_max": float(late.max()), **pred})
            pred = predictions(alpha0, c0, HEADINGS[0])
            ax.axhline(pred["y_star_paper"], color=cols[ci], ls=(0, (1, 3)), lw=1.2)
        chain = results[n_spp + gi]
        yc = np.asarray(chain["y"][0])
        tc = np.arange(len(yc)) * chain["every"]
        ax.plot(tc[::5], yc[::5], "o", ms=2.5, color="k", label=f"bead chain, C0 L = {C0S[1]:+.4f}, up")
        spp = np.asarray(results[gi * len(C0S) + 1]["y"][0])[: len(yc)]
        pred = predictions(alpha0, C0S[1], HEADINGS[0])
        rows.append({"alpha0": alpha0, "c0_L": C0S[1], "theta0": HEADINGS[0], "model": "bead-chain",
                     "beats": CHAIN_BEATS, "y_max": float(yc.max()), "y_min": float(yc.min()), **pred})
        ax.axhline(-(1.0 - 0.05) / alpha0, color="0.6", lw=0.8)
        ax.set_xlabel("beats")
        ax.set_ylabel("y (L); eta = eta0 (1 + alpha0 y), floor 0.05 eta0 (grey line)")
        ax.set_title(f"alpha0 = {alpha0}: paths (orientation model, N = 30), paper's y* dotted", fontsize=10)
        ax.legend(fontsize=7, loc="upper right")
        # rows of the summary: the chain's depth, the invariant's, and the paper's y*
        dev = abs(yc.max() - spp.max()) / yc.max()
        checks.append(Check("penetration", f"depth reached, alpha0 = {alpha0}, C0 L = {C0S[1]}, heading up "
                            "(orientation model against the bead chain)", f"chain {yc.max():.3g} L",
                            f"orientation model {spp.max():.4g} L", "5 %", dev <= 0.05,
                            f"{CHAIN_BEATS} beats"))
        local = pred["depth_invariant_local"]
        checks.append(Check("penetration", f"depth from the conserved quantity (local rates), alpha0 = {alpha0}, "
                            f"C0 L = {C0S[1]}", f"chain {yc.max():.3g} L", f"{local:.4g} L", "10 %",
                            abs(local - yc.max()) <= 0.1 * yc.max(), f"constant rates at eta0: "
                            f"{pred['depth_invariant']:.3g} L; b = Omega1 L / v = {pred['b']:.3f}"))
        late = np.asarray(results[gi * len(C0S) + 1]["y"][0])[len(yc):]
        settles = bool(late.size and np.all(np.abs(late - pred["y_star_paper"])
                                            <= 0.2 * max(1.0, abs(pred["y_star_paper"]))))
        checks.append(Check("penetration", f"the paper's claim: settles at y*, alpha0 = {alpha0}, C0 L = {C0S[1]}",
                            f"y* = {pred['y_star_paper']:.3g} L (local rates {pred['y_star_local']:.3g} L)",
                            f"orbits over y = {late.min():.3g} .. {late.max():.3g} L (beats {CHAIN_BEATS}..{BEATS})",
                            "within 20 % of y*", settles, "y* is a centre of the SPP, not an attractor; the depth "
                            "exceeds it by (1 + b) / b"))
    syn = _synthetic()
    ax = axes[2]
    bs = np.logspace(-1.2, 1.2, 100)
    ax.loglog(bs, (1.0 + bs) / bs, "k--", lw=1.2, label="(1 + b) / b (start far below y*, heading up)")
    ax.loglog([s["b"] for s in syn], [s["u_max"] / s["u_star"] for s in syn], "o", color="tab:red",
              label="constant-rate SPP, integrated (start u = u* / 4)")
    for r in rows:
        if r["model"] == "spp" and r["theta0"] == HEADINGS[0] and r["b"] > 0:
            u0 = 1.0 / r["alpha0"]
            ax.loglog(r["b"], (r["y_max"] + u0) / (r["y_star_paper"] + u0), "s", color="tab:blue", ms=4)
    ax.plot([], [], "s", color="tab:blue", ms=4, label="this flagellum (orientation model), depth / y*")
    ax.axhline(1.0, color="0.5", lw=0.8)
    ax.set_xlabel("b = Omega1 L / v")
    ax.set_ylabel("deepest u / u*  (u = eta / (L G))")
    ax.set_title("where y* bounds the excursion: b >> 1 (local rates: deeper)", fontsize=10)
    ax.legend(fontsize=7)
    save(fig, out / "penetration.png", cfg)
    write_csv(out / "penetration.csv", rows + [{"model": "constant-rate SPP", **s} for s in syn])
    big = syn[-1]
    checks.append(Check("penetration", f"the paper's y* bounds the excursion when b >> 1 (constant-rate SPP, b = "
                        f"{big['b']:g}, start at u* / 4 heading up)", "deepest u = u*",
                        f"deepest u = {big['u_max'] / big['u_star']:.3f} u*", "20 %",
                        abs(big["u_max"] / big["u_star"] - 1.0) <= 0.2, "(1 + b) / b of u*: the claim's condition"))
    ups = [r for r in rows if r["model"] == "spp" and r["theta0"] == HEADINGS[0]]
    for alpha0 in GRADIENTS:
        depths = [r["y_max"] for r in ups if r["alpha0"] == alpha0]      # in the order of C0S, |C0| rising
        order = depths[0] > depths[1] > depths[2] if abs(C0S[0]) < abs(C0S[1]) < abs(C0S[2]) else False
        checks.append(Check("penetration", f"the paper's claim: a smaller Omega0 (|C0|) goes deeper, alpha0 = "
                            f"{alpha0}", "deeper as |C0| falls", ", ".join(f"{d:.3g}" for d in depths) + " L",
                            "ordered", order, f"C0 L = {', '.join(f'{c:+g}' for c in C0S)}, heading up, "
                            f"{BEATS} beats"))
    worst = max(abs(s["u_max"] / s["u_max_invariant"] - 1.0) for s in syn)
    checks.append(Check("penetration", "deepest u of the integrated constant-rate SPP against its conserved "
                        "quantity", "(the invariant)", f"worst {worst:.1e} relative over b = 0.1 .. 10", "1e-4",
                        worst <= 1e-4, "RK4, dt = 0.02 L / v"))
    return checks


FIGURE = Figure("penetration", "depth y* in an absolute gradient: the paper's discussion claim, tested "
                "(not in the default set)", penetration_points, penetration_make)
