"""Symmetric beat (C0 = 0): theta(t), Omega(alpha), Omega(theta), Omega1 against amplitude and L/lambda."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from viscogym.analysis import theory
from viscogym.analysis.theory import PAPER_OMEGA1_TAU
from .common import (ALPHA, FRICTION_RATIO, PAPER_STYLE, THEORY_STYLE, TRANSIENT, Check, Config,
                     Figure, angles_point, colors, comoving, fit_cosine, long_point, pyplot, rel, save, uniform,
                     write_csv)

# ------------------------------------------------------------------------------------------- theta(t)
def _theta_t_runs(cfg: Config):
    alphas = cfg.pick((0.1, 0.2, 0.4, 0.6, 0.8), (0.2, 0.4, 0.8))
    runs = [(0.0, 0.0)] + [(a, 0.0) for a in alphas] + [(ALPHA, math.pi)]
    return runs, cfg.pick(200, 100)


def theta_t_points(cfg: Config):
    runs, beats = _theta_t_runs(cfg)
    return [long_point(cfg, th0, beats, comoving(a)) for a, th0 in runs]


def spp_theta(theta_start: float, alpha: float, t_end: float, omega1: float = PAPER_OMEGA1_TAU, omega0: float = 0.0):
    """theta(t) of dtheta/dt = Omega0 + Omega1 alpha cos(theta) from theta_start (the SPP model)."""
    t, _, _, th = theory.spp_trajectory(omega0, omega1, alpha, 0.0, theta_start, t_end, 0.25)
    return t, th


def theta_t_make(cfg, points, results, out: Path):
    plt = pyplot()
    runs, beats = _theta_t_runs(cfg)
    fig, ax = plt.subplots(figsize=(9.5, 4.8))
    cols = colors(len(runs))
    rows, worst, where = [], 0.0, ""
    for (alpha, th0), res, col in zip(runs, results, cols):
        th = np.asarray(res["theta"])
        t = np.arange(len(th)) + 0.5
        ts, thp = spp_theta(th[TRANSIENT], alpha, t[-1] - t[TRANSIENT])
        ts = ts + t[TRANSIENT]
        theo = np.interp(t[TRANSIENT:], ts, thp)
        dev = np.abs(theo - th[TRANSIENT:])
        if dev.max() > worst:
            worst = float(dev.max())
            where = f"worst at alpha = {alpha:g}, theta = {th[TRANSIENT + int(np.argmax(dev))]:.2f}"
        label = f"alpha = {alpha:g}" + (", theta0 = pi" if th0 else "")
        ax.plot(t, th, "o", ms=2.5, color=col, label=label)
        ax.plot(ts, thp, color=col, ls="--", lw=1.2)
        for i in range(len(th)):
            rows.append({"alpha": alpha, "theta0": th0, "t_tau": float(t[i]), "theta_sim": float(th[i]),
                         "theta_spp_paper_omega1": float(np.interp(t[i], ts, thp)) if i >= TRANSIENT else None})
    ax.plot([], [], "k--", lw=1.2, label=f"SPP theory, Omega1 tau = {PAPER_OMEGA1_TAU} (paper)")
    ax.axhline(math.pi / 2, color="0.5", lw=0.8, ls=":")
    ax.text(1, math.pi / 2 + 0.04, "theta = pi/2 (up the gradient)", fontsize=8, color="0.4")
    ax.set_xlabel("t / tau")
    ax.set_ylabel("beat-averaged theta (rad)")
    ax.set_title("Orientation in a viscosity gradient (C0 = 0)")
    ax.legend(fontsize=8, loc="center left", bbox_to_anchor=(1.01, 0.5))
    save(fig, out / "theta-t.png", cfg)
    write_csv(out / "theta-t.csv", rows)
    up = np.asarray(results[runs.index((ALPHA, 0.0))]["theta"])
    down = np.asarray(results[-1]["theta"])
    flat = np.asarray(results[0]["theta"])
    flat_rate = abs(float(np.polyfit(np.arange(len(flat) - TRANSIENT), flat[TRANSIENT:], 1)[0]))
    positive = up[-1] > up[TRANSIENT] + 0.1 and down[-1] < down[TRANSIENT] - 0.1 and up[-1] < math.pi / 2 < down[-1]
    return [
        Check("theta-t", "turning towards +y from either side (alpha = 0.4, theta0 = 0 and pi)",
              "positive viscotaxis", f"theta: {up[TRANSIENT]:.3f} -> {up[-1]:.3f}, {down[TRANSIENT]:.3f} -> {down[-1]:.3f}",
              "both approach pi/2", bool(positive)),
        Check("theta-t", "theta(t) against the SPP solution with the paper's Omega1",
              "dtheta/dt = Omega1 alpha cos(theta)", f"max |dtheta| = {worst:.3f} rad", "< 0.05 rad", worst < 0.05,
              f"{len(runs) - 2} gradients, {beats} beats; {where}"),
        Check("theta-t", "no rotation without a gradient (alpha = 0, C0 = 0)", "Omega0 = 0",
              f"|Omega tau| = {flat_rate:.1e}", "< 1e-6", flat_rate < 1e-6, f"slope over {len(flat) - TRANSIENT} beats"),
    ]


# ------------------------------------------------------------------------------------------- Omega(alpha)
def _alphas(cfg):
    return cfg.pick((-0.8, -0.6, -0.4, -0.2, 0.0, 0.2, 0.4, 0.6, 0.8, 1.0), (-0.4, 0.0, 0.2, 0.4, 0.8))


def omega_alpha_points(cfg: Config):
    return [angles_point(cfg, [0.0], comoving(a)) for a in _alphas(cfg)]


def omega_alpha_make(cfg, points, results, out: Path):
    plt = pyplot()
    alphas = np.array(_alphas(cfg))
    om = np.array([r["omega"][0] for r in results])
    thm = np.array([r["theta_mid"][0] for r in results])
    omega1 = fit_cosine(thm, om, alphas)
    nz = alphas != 0
    per = om[nz] / (alphas[nz] * np.cos(thm[nz]))
    lin_dev = float(np.max(np.abs(per / omega1 - 1.0)))
    zero = float(abs(om[~nz][0])) if (~nz).any() else 0.0
    at_paper = float(per[list(alphas[nz]).index(ALPHA)])
    fig, ax = plt.subplots(figsize=(6.4, 4.6))
    a = np.linspace(alphas.min(), alphas.max(), 50)
    ax.plot(alphas, om, "o", color="tab:red", label="simulation (theta0 = 0, slope over beats 2..11)")
    ax.plot(a, omega1 * a, color="tab:red", ls="--", label=f"linear fit: Omega1 tau = {omega1:.5f}")
    ax.plot(a, PAPER_OMEGA1_TAU * a, **PAPER_STYLE, label=f"paper: Omega1 tau = {PAPER_OMEGA1_TAU}")
    ax.axhline(0, color="0.8", lw=0.6)
    ax.axvline(0, color="0.8", lw=0.6)
    ax.set_xlabel("alpha = L |grad eta| / eta0")
    ax.set_ylabel("Omega tau (rad per beat)")
    ax.set_title("Rotation rate against the viscosity gradient (C0 = 0)")
    ax.legend(fontsize=8)
    save(fig, out / "omega-alpha.png", cfg)
    write_csv(out / "omega-alpha.csv", [
        {"alpha": float(al), "omega_tau": float(w), "theta_mid": float(t), "omega1_tau_point": (float(w / (al * math.cos(t))) if al else None),
         "fit_omega_tau": float(omega1 * al * math.cos(t)), "paper_omega_tau": float(PAPER_OMEGA1_TAU * al)}
        for al, w, t in zip(alphas, om, thm)])
    return [
        Check("omega-alpha", "Omega1 tau from the linear fit of Omega against alpha", f"{PAPER_OMEGA1_TAU}",
              f"{omega1:.5f}", "2 %", rel(omega1, PAPER_OMEGA1_TAU) < 0.02, cfg.label),
        Check("omega-alpha", f"Omega1 tau = Omega / (alpha cos theta) at alpha = {ALPHA}, theta0 = 0", f"{PAPER_OMEGA1_TAU}",
              f"{at_paper:.5f}", "2 %", rel(at_paper, PAPER_OMEGA1_TAU) < 0.02, cfg.label),
        Check("omega-alpha", "Omega linear in alpha (Omega / (alpha cos theta) over the grid)", "Omega ~ Omega1 alpha",
              f"max deviation {lin_dev:.1%} (|alpha| <= {abs(alphas).max():g})", "5 %", lin_dev < 0.05),
        Check("omega-alpha", "Omega at alpha = 0 (symmetric beat)", "0", f"{zero:.1e}", "< 1e-6", zero < 1e-6),
    ]


# ------------------------------------------------------------------------------------------- Omega(theta)
def _theta_alphas(cfg):
    return cfg.pick((0.2, 0.4, 0.6, 0.8), (0.4, 0.8))


def omega_theta_points(cfg: Config):
    return [angles_point(cfg, cfg.angles(), comoving(a)) for a in _theta_alphas(cfg)]


def omega_theta_make(cfg, points, results, out: Path):
    plt = pyplot()
    alphas = _theta_alphas(cfg)
    th = np.concatenate([r["theta_mid"] for r in results])
    om = np.concatenate([r["omega"] for r in results])
    al = np.concatenate([[a] * len(r["omega"]) for a, r in zip(alphas, results)])
    omega1 = fit_cosine(th, om, al)
    resid = om - omega1 * al * np.cos(th)
    rms = float(np.sqrt(np.mean((resid / (omega1 * al)) ** 2)))
    per_alpha = {a: fit_cosine(r["theta_mid"], r["omega"], a) for a, r in zip(alphas, results)}
    fig, ax = plt.subplots(figsize=(9.5, 4.8))
    grid = np.linspace(-math.pi, math.pi, 200)
    rows = []
    for a, r, col in zip(alphas, results, colors(len(alphas))):
        t = np.asarray(r["theta_mid"])
        w = np.asarray(r["omega"])
        order = np.argsort(np.mod(t + math.pi, 2 * math.pi))
        ax.plot(np.mod(t + math.pi, 2 * math.pi)[order] - math.pi, w[order], "o", color=col, label=f"alpha = {a:g}")
        ax.plot(grid, omega1 * a * np.cos(grid), color=col, ls="--", lw=1.2)
        ax.plot(grid, PAPER_OMEGA1_TAU * a * np.cos(grid), **{**PAPER_STYLE, "lw": 1.0})
        a1 = fit_cosine(t, w, a)
        for t0, ti, wi in zip(r["theta0"], t, w):
            rows.append({"alpha": a, "theta0": t0, "theta_mid": float(ti), "omega_tau": float(wi),
                         "fit_omega_tau": float(omega1 * a * math.cos(ti)), "paper_omega_tau": float(PAPER_OMEGA1_TAU * a * math.cos(ti)),
                         "omega1_tau_this_alpha": a1})
    ax.plot([], [], "k--", lw=1.2, label=f"fit Omega1 alpha cos(theta), Omega1 tau = {omega1:.5f}")
    ax.plot([], [], **PAPER_STYLE, label=f"paper, Omega1 tau = {PAPER_OMEGA1_TAU}")
    ax.set_xlabel("theta (rad), mid-window beat average")
    ax.set_ylabel("Omega tau (rad per beat)")
    ax.set_xlim(-math.pi, math.pi)
    ax.set_title("Rotation rate against orientation (C0 = 0)")
    ax.legend(fontsize=8, loc="center left", bbox_to_anchor=(1.01, 0.5))
    save(fig, out / "omega-theta.png", cfg)
    write_csv(out / "omega-theta.csv", rows)
    return [
        Check("omega-theta", "Omega1 tau, one-parameter cosine fit of Omega(theta) over all alpha", f"{PAPER_OMEGA1_TAU}",
              f"{omega1:.5f}", "2 %", rel(omega1, PAPER_OMEGA1_TAU) < 0.02,
              f"{cfg.label}, {len(om)} points; per alpha: " + ", ".join(f"{a:g}: {w:.5f}" for a, w in per_alpha.items())),
        Check("omega-theta", "cosine form: rms residual / (Omega1 alpha)", "Omega = Omega1 alpha cos(theta)",
              f"{rms:.1%}", "10 %", rms < 0.10),
    ]


# ------------------------------------------------------------------------------------------- Omega1(A_b)
# The amplitude on the x axis is the paper's: the linear-theory amplitude of the curvature wave,
# A_b = (qL)^2 Ac L / sqrt((qL)^8 + Sp^8) L (= lambda^2 Ac / (4 pi^2) for the stiff beat). The measured
# amplitudes are drawn against it in panel (b): the project's A_b (half the peak-to-peak lateral
# excursion, docs/conventions.md) includes the rocking of the free flagellum and is about 40 % larger at
# small amplitude; the travelling-wave fit (tasks.shape_measures) follows the linear theory there.
def _acs(cfg):
    return cfg.pick((1.0, 1.5, 2.0, 3.0, 4.0, 5.0, 6.28, 7.0, 8.0), (2.0, 4.0, 6.28, 8.0))


def nominal_amplitude(ac_l: float, wavelength: float = 1.0, sp4: float = 100.0) -> float:
    return float(theory.beat_amplitude_vs_sp4(ac_l, 2.0 * math.pi / wavelength, sp4))


def amplitude_points(cfg: Config):
    pts = []
    for ac in _acs(cfg):
        pts.append(angles_point(cfg, [0.0], comoving(ALPHA, **{"flagellum.amplitude": ac})))
        pts.append(angles_point(cfg, [0.0], uniform(**{"flagellum.amplitude": ac}), friction=True))
    return pts


def amplitude_make(cfg, points, results, out: Path):
    plt = pyplot()
    acs = _acs(cfg)
    g, u = results[0::2], results[1::2]
    om1 = np.array([r["omega"][0] / (ALPHA * math.cos(r["theta_mid"][0])) for r in g])
    nom = np.array([nominal_amplitude(ac) for ac in acs])
    amp = np.array([r["amplitude"][0] for r in u])
    wave = np.array([r["wave_amplitude"][0] for r in u])
    v = np.array([r["speed"][0] for r in u])
    xi = np.array([r["xi_ratio"][0] for r in u])
    ana = theory.omega_analytic(v, nom, 1.0, FRICTION_RATIO, 1.0, 0.0, friction_correction=1.0 / xi)
    ana_pp = theory.omega_analytic(v, amp, 1.0, FRICTION_RATIO, 1.0, 0.0, friction_correction=1.0 / xi)
    ana_rod = theory.omega_analytic(v, nom, 1.0, FRICTION_RATIO, 1.0, 0.0)
    c4 = float(np.exp(np.mean(np.log(om1) - 4 * np.log(nom))))
    expo, _ = np.polyfit(np.log(nom), np.log(om1), 1)
    expo_pp, _ = np.polyfit(np.log(amp), np.log(om1), 1)
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(12, 4.8), gridspec_kw={"width_ratios": [1.3, 1]})
    a = np.geomspace(nom.min() * 0.9, nom.max() * 1.1, 50)
    ax.loglog(nom, om1, "o", color="tab:red", ms=7, label="simulation")
    ax.loglog(a, c4 * a**4, color="tab:red", ls="--", label=f"fit Omega1 tau = {c4:.3g} (A_b/L)^4")
    ax.loglog(nom, ana, "s-", color="tab:blue", ms=4,
              label="analytic, eq. omegaanalytical_corr (measured v, xi_R,F)")
    ax.loglog(nom, ana_rod, "^:", color="tab:blue", ms=4, alpha=0.6, label="analytic with rod friction, eq. omegaanalytical")
    ax.loglog(nom, ana_pp, "v:", color="tab:purple", ms=4, alpha=0.7,
              label="analytic with the measured peak-to-peak A_b")
    ax.set_xlabel("A_b / L  (linear theory of the curvature wave, = lambda^2 Ac / 4 pi^2 L)")
    ax.set_ylabel("Omega1 tau")
    ax.set_title(f"(a) viscotactic response against beat amplitude (alpha = {ALPHA})", fontsize=10)
    ax.legend(fontsize=7)
    bx.plot(nom, amp, "o-", color="tab:orange", label="measured: half peak-to-peak (docs/conventions.md)")
    bx.plot(nom, wave, "s-", color="tab:green", label="measured: travelling-wave fit (rocking removed)")
    bx.plot([0, nom.max()], [0, nom.max()], **THEORY_STYLE, label="linear theory")
    bx.set_xlabel("A_b / L  (linear theory)")
    bx.set_ylabel("measured amplitude / L")
    bx.set_title("(b) measured against nominal amplitude", fontsize=10)
    bx.legend(fontsize=7)
    save(fig, out / "omega1-amplitude.png", cfg)
    write_csv(out / "omega1-amplitude.csv", [
        {"ac_l": ac, "amplitude_b_linear_theory": float(An), "amplitude_b_measured_pp": float(A), "amplitude_wave_fit": float(W),
         "speed": float(s_), "xi_rf_over_rod": float(x), "omega1_tau_sim": float(w), "omega1_tau_analytic": float(an),
         "omega1_tau_analytic_measured_pp": float(ap), "omega1_tau_analytic_rod": float(ar), "fit_a4": float(c4 * An**4)}
        for ac, An, A, W, s_, x, w, an, ap, ar in zip(acs, nom, amp, wave, v, xi, om1, ana, ana_pp, ana_rod)])
    ratio = ana / om1
    ratio_pp = ana_pp / om1
    return [
        Check("omega1-amplitude", "power law of Omega1 in A_b (free log-log fit)", "Omega1 ~ (A_b/L)^4",
              f"exponent {expo:.2f}", "4 +- 0.4", abs(expo - 4) < 0.4,
              f"A_b/L {nom.min():.3f}..{nom.max():.3f} (linear theory); against the measured peak-to-peak A_b: {expo_pp:.2f}"),
        Check("omega1-amplitude", "analytic Omega1 (friction-corrected) / simulation", "agree very well",
              f"{ratio.min():.2f} .. {ratio.max():.2f}", "within 15 %", bool(np.all(np.abs(ratio - 1) < 0.15)),
              f"with the measured peak-to-peak A_b instead: {ratio_pp.min():.2f} .. {ratio_pp.max():.2f}"),
    ]


# ------------------------------------------------------------------------------------------- Omega1(L/lambda)
TARGET = 0.16  # A_b / lambda


def _ratios(cfg):
    return cfg.pick((0.4, 0.5, 0.625, 0.8, 1.0, 1.25, 1.6, 2.0, 2.5), (0.5, 1.0, 2.0))


def length_points(cfg: Config):
    return [{"task": "length", "n": cfg.n, "wavelength": round(1.0 / x, 12), "target": TARGET, "alpha": ALPHA}
            for x in _ratios(cfg)]


def length_make(cfg, points, results, out: Path):
    plt = pyplot()
    x = np.array(_ratios(cfg))
    lam = 1.0 / x
    om1 = np.array([r["omega"] / (ALPHA * math.cos(r["theta_mid"])) for r in results])
    amp = np.array([r["amplitude"] for r in results])
    wave = np.array([r["wave_amplitude"] for r in results])
    v = np.array([r["speed"] for r in results])
    xi = np.array([r["xi_ratio"] for r in results])
    nom = TARGET * lam
    ana = theory.omega_analytic(v, nom, 1.0, FRICTION_RATIO, 1.0, 0.0, friction_correction=1.0 / xi)
    fig, ax = plt.subplots(figsize=(6.4, 4.6))
    ax.plot(x, om1, "o-", color="tab:red", label="simulation")
    ax.plot(x, ana, "s-", color="tab:blue", ms=5, label="analytic, eq. omegaanalytical_corr (A_b = 0.16 lambda)")
    ax.axvline(1.0, **PAPER_STYLE, label="paper: optimum near lambda = L")
    ax.set_xlabel("L / lambda")
    ax.set_ylabel("Omega1 tau")
    ax.set_title(f"Omega1 against flagellum length, A_b / lambda = {TARGET} (alpha = {ALPHA})", fontsize=10)
    ax.legend(fontsize=8)
    save(fig, out / "omega1-length.png", cfg)
    write_csv(out / "omega1-length.csv", [
        {"l_over_lambda": float(xx), "lambda_over_l": float(lm), "ac_l": r["ac"], "amplitude_b_over_lambda_nominal": TARGET,
         "amplitude_pp_over_lambda_measured": float(A / lm), "amplitude_wave_over_lambda_measured": float(W / lm),
         "speed": float(s_), "xi_rf_over_rod": float(xr), "omega1_tau_sim": float(w), "omega1_tau_analytic": float(an)}
        for xx, lm, r, A, W, s_, xr, w, an in zip(x, lam, results, amp, wave, v, xi, om1, ana)])
    best = float(x[int(np.argmax(om1))])
    long_ = x >= 1.0
    dev = float(np.max(np.abs(ana[long_] / om1[long_] - 1.0)))
    short = x < 1.0
    dev_s = float(np.max(np.abs(ana[short] / om1[short] - 1.0))) if short.any() else float("nan")
    return [
        Check("omega1-length", "L / lambda of the largest Omega1 (A_b / lambda = 0.16)", "lambda ~ L",
              f"{best:g}", "0.8 .. 1.25", 0.8 <= best <= 1.25,
              f"grid {x.min():g}..{x.max():g}; measured peak-to-peak A_b/lambda {np.min(amp / lam):.3f}..{np.max(amp / lam):.3f}"),
        Check("omega1-length", "analytic / simulated Omega1 for L >= lambda", "good agreement for L > lambda",
              f"max deviation {dev:.0%}", "25 %", dev < 0.25, f"L < lambda (paper: deviations expected): up to {dev_s:.0%}"),
    ]


FIGURES = [
    Figure("theta-t", "beat-averaged theta(t) for several alpha, with the SPP solution", theta_t_points, theta_t_make),
    Figure("omega-alpha", "Omega against alpha, linear fit giving Omega1", omega_alpha_points, omega_alpha_make),
    Figure("omega-theta", "Omega(theta) for several alpha, cosine fit", omega_theta_points, omega_theta_make),
    Figure("omega1-amplitude", "Omega1 against beat amplitude, (A_b/L)^4 law and analytic Omega", amplitude_points, amplitude_make),
    Figure("omega1-length", "Omega1 against L/lambda at A_b/lambda = 0.16", length_points, length_make),
]
