"""Flagellar elasticity: amplitude, speed and Omega1 against the sperm number, Omega(theta) at several
Sp^4, and the rotational friction xi_R,F / xi_R,rod.

The master curve. The scene is dimensionless (L = tau = xi_perp = 1), so a scene has one elastic
parameter, flagellum.sp4, and the master curve Omega1 tau = Gamma(Sp^4) would hold by construction.
To show it numerically, each Sp^4 is also reached in physical units the scene cannot express (see
:class:`viscogym.reproduce.tasks.RescaledSwimmers`): from the reference omega = 2 pi, kappa = 2 pi / 100,
xi_perp = 1 (Sp^4 = 100), vary kappa (the scene's own sp4), or the beat frequency omega at fixed kappa
and xi_perp, or the friction xi_perp at fixed omega and kappa (friction_ratio fixed at 1.81). Runs of
different combinations at the same Sp^4 must agree to rounding; runs at other Sp^4 must fall on the
same curve.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from viscogym.analysis import theory
from .common import (AC_L, ALPHA, FRICTION_RATIO, SP4_BEATS, SP4_TRANSIENT, THEORY_STYLE, Check, Config, Figure,
                     angles_point, colors, comoving, fit_offset_cosine, label_omega_theta, pyplot, save, uniform,
                     write_csv)
from viscogym.utils.angles import wrap

MARKERS = {"kappa": ("o", "tab:red", "vary kappa (omega, xi_perp fixed)"),
           "omega": ("s", "tab:blue", "vary omega (kappa, xi_perp fixed)"),
           "xi": ("^", "tab:green", "vary xi_perp (omega, kappa fixed)")}
Q_L = 2.0 * math.pi


def sp4_runs(cfg: Config) -> list[tuple[str, float]]:
    grid = list(cfg.pick((1.0, 3.0, 10.0, 30.0, 100.0, 300.0, 1000.0, 3000.0, 10000.0), (10.0, 100.0, 1000.0, 10000.0)))
    mids = [round(math.sqrt(a * b), 6) for a, b in zip(grid, grid[1:])]
    runs = [("kappa", s) for s in grid]
    runs += [("omega", s) for s in grid[0::2] + mids[0::2]]
    runs += [("xi", s) for s in grid[1::2] + mids[1::2]]
    return runs


def _rescaled(cfg, combo, sp4, over, friction=False):
    p = {"task": "rescaled", "n": cfg.n, "combo": combo, "sp4": float(sp4), "thetas": [0.0], "beats": SP4_BEATS,
         "transient": SP4_TRANSIENT, "over": dict(sorted(over.items()))}
    if friction:
        p["friction"] = True
    return p


def sp4_points(cfg: Config):
    pts = []
    for combo, s in sp4_runs(cfg):
        pts.append(_rescaled(cfg, combo, s, comoving(ALPHA)))
        pts.append(_rescaled(cfg, combo, s, uniform(), friction=True))
    return pts


def sp4_table(cfg, results) -> list[dict]:
    rows = []
    for (combo, s), g, u in zip(sp4_runs(cfg), results[0::2], results[1::2]):
        om1 = g["omega"][0] / (ALPHA * math.cos(g["theta_mid"][0]))
        amp, v, xi = u["amplitude"][0], u["speed"][0], u["xi_ratio"][0]
        a_th = float(theory.beat_amplitude_vs_sp4(AC_L, Q_L, s))
        wave = u["wave_amplitude"][0]
        rows.append({"combination": combo, "sp4": s, "amplitude_b": amp, "amplitude_wave_fit": wave,
                     "amplitude_theory": a_th, "speed": v, "omega1_tau": om1, "xi_rf_over_rod": xi, "l_eff": u["l_eff"][0],
                     "omega1_theory": float(theory.omega_analytic(v, a_th, 1, FRICTION_RATIO, 1, 0, 1 / xi)),
                     "omega1_theory_measured_pp": float(theory.omega_analytic(v, amp, 1, FRICTION_RATIO, 1, 0, 1 / xi)),
                     "omega1_theory_measured_wave": float(theory.omega_analytic(v, wave, 1, FRICTION_RATIO, 1, 0, 1 / xi))})
    return rows


def collapse(rows, key) -> float:
    """Largest relative difference of ``key`` between combinations at the same Sp^4."""
    worst = 0.0
    by = {}
    for r in rows:
        by.setdefault(r["sp4"], []).append(r[key])
    for vals in by.values():
        if len(vals) > 1:
            worst = max(worst, (max(vals) - min(vals)) / max(abs(v) for v in vals))
    return worst


def _scatter(ax, rows, key, log_y=False):
    for combo, (m, col, lab) in MARKERS.items():
        sel = sorted((r for r in rows if r["combination"] == combo), key=lambda r: r["sp4"])
        fill = "full" if combo == "kappa" else "none"
        ax.plot([r["sp4"] for r in sel], [r[key] for r in sel], m, color=col, ms=8 if combo == "kappa" else 6,
                fillstyle=fill, ls="none", label=lab)
    ax.set_xscale("log")
    if log_y:
        ax.set_yscale("log")


def _sorted_kappa(rows):
    return sorted((r for r in rows if r["combination"] == "kappa"), key=lambda r: r["sp4"])


def amplitude_sp4_make(cfg, points, results, out: Path):
    plt = pyplot()
    rows = sp4_table(cfg, results)
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    _scatter(ax, rows, "amplitude_b")
    k = _sorted_kappa(rows)
    ax.plot([r["sp4"] for r in k], [r["amplitude_wave_fit"] for r in k], "D-", color="tab:orange", ms=4, lw=0.8,
            fillstyle="none", label="travelling-wave fit amplitude (rocking removed)")
    s_ = np.geomspace(min(r["sp4"] for r in rows) / 2, max(r["sp4"] for r in rows) * 2, 200)
    ax.plot(s_, theory.beat_amplitude_vs_sp4(AC_L, Q_L, s_), **THEORY_STYLE,
            label="theory |h0|/L = (qL)^2 Ac L / sqrt((qL)^8 + Sp^8)")
    ax.set_xlabel("Sp^4 = L^4 xi_perp omega / kappa")
    ax.set_ylabel("A_b / L  (markers: half peak-to-peak)")
    ax.set_title(f"Beat amplitude against sperm number (Ac L = {AC_L}, lambda = L)", fontsize=10)
    ax.legend(fontsize=7)
    save(fig, out / "amplitude-sp4.png", cfg)
    write_csv(out / "amplitude-sp4.csv", [{k_: r[k_] for k_ in ("combination", "sp4", "amplitude_b", "amplitude_wave_fit",
                                                                 "amplitude_theory")} for r in rows])
    stiff = [r for r in k if r["sp4"] <= 1000]
    dev = max(abs(r["amplitude_b"] / r["amplitude_theory"] - 1) for r in stiff)
    dev_w = max(abs(r["amplitude_wave_fit"] / r["amplitude_theory"] - 1) for r in k)
    floppy = [r for r in k if r["sp4"] > 1000]
    dev_f = max((abs(r["amplitude_b"] / r["amplitude_theory"] - 1) for r in floppy), default=float("nan"))
    wave_down = all(b["amplitude_wave_fit"] < a["amplitude_wave_fit"] for a, b in zip(k, k[1:]))
    pp_peak = max(k, key=lambda r: r["amplitude_b"])
    spread = collapse(rows, "amplitude_b")
    return [
        Check("amplitude-sp4", "A_b (half peak-to-peak) against the linear theory, Sp^4 <= 1000", "eq. beatampl_sp",
              f"max deviation {dev:.1%}", "15 %", dev < 0.15, f"Sp^4 > 1000: up to {dev_f:.0%}"),
        Check("amplitude-sp4", "travelling-wave amplitude against the linear theory, all Sp^4", "eq. beatampl_sp",
              f"max deviation {dev_w:.0%}", "15 %", dev_w < 0.15,
              " ".join(f"{r['sp4']:g}: {r['amplitude_wave_fit']:.3f}/{r['amplitude_theory']:.3f}" for r in k[::2])),
        Check("amplitude-sp4", "amplitude decreases monotonically with Sp^4 (travelling-wave fit)", "strong, monotonic decrease",
              " > ".join(f"{r['amplitude_wave_fit']:.3f}" for r in k), "monotonic", wave_down,
              f"half peak-to-peak A_b peaks at Sp^4 = {pp_peak['sp4']:g} ({pp_peak['amplitude_b']:.3f}) and falls beyond"),
        Check("amplitude-sp4", "one master curve: A_b across omega / kappa / xi at equal Sp^4", "single master curve",
              f"max rel. difference {spread:.1e}", "< 1e-9", spread < 1e-9),
    ]


def master_make(cfg, points, results, out: Path):
    plt = pyplot()
    rows = sp4_table(cfg, results)
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(12, 4.8))
    _scatter(a1, rows, "speed")
    k = _sorted_kappa(rows)
    a1.set_xlabel("Sp^4 = L^4 xi_perp omega / kappa")
    a1.set_ylabel("v tau / L  (alpha = 0)")
    a1.set_title("(a) swimming speed")
    a1.legend(fontsize=8)
    _scatter(a2, rows, "omega1_tau")
    a2.plot([r["sp4"] for r in k], [r["omega1_theory"] for r in k], **THEORY_STYLE,
            label="analytic: eq. omegaanalytical_corr, A_b from eq. beatampl_sp, measured v, xi_R,F")
    a2.plot([r["sp4"] for r in k], [r["omega1_theory_measured_pp"] for r in k], color="tab:purple", ls="-.", lw=1,
            label="analytic with the measured peak-to-peak A_b")
    a2.axhline(0, color="0.8", lw=0.6)
    a2.set_xlabel("Sp^4 = L^4 xi_perp omega / kappa")
    a2.set_ylabel(f"Omega1 tau (alpha = {ALPHA})")
    a2.set_title("(b) viscotactic response")
    a2.legend(fontsize=7)
    save(fig, out / "speed-omega1-sp4.png", cfg)
    write_csv(out / "speed-omega1-sp4.csv", [{k_: r[k_] for k_ in ("combination", "sp4", "speed", "omega1_tau",
                                                                    "omega1_theory", "omega1_theory_measured_pp", "omega1_theory_measured_wave",
                                                                    "amplitude_theory", "amplitude_b", "xi_rf_over_rod")} for r in rows])
    worst = max(collapse(rows, "speed"), collapse(rows, "omega1_tau"))
    low = [r for r in k if r["sp4"] <= 10]
    plateau = abs(low[0]["omega1_tau"] / low[-1]["omega1_tau"] - 1) if len(low) >= 2 else float("nan")
    high = [r for r in k if r["sp4"] >= 100]
    decreasing = all(b["omega1_tau"] < a["omega1_tau"] for a, b in zip(high, high[1:]))
    ok_range = [r for r in k if r["sp4"] <= 1000]
    dev = max(abs(r["omega1_theory"] / r["omega1_tau"] - 1) for r in ok_range)
    dev_p = max(abs(r["omega1_theory_measured_pp"] / r["omega1_tau"] - 1) for r in ok_range)
    checks = [
        Check("speed-omega1-sp4", "one master curve: v and Omega1 across omega / kappa / xi at equal Sp^4",
              "Omega1 tau = Gamma(Sp^4)", f"max rel. difference {worst:.1e}", "< 1e-9", worst < 1e-9,
              f"{len(rows)} runs, {len({r['sp4'] for r in rows})} values of Sp^4"),
        Check("speed-omega1-sp4", "Omega1 decreases with Sp^4 (Sp^4 >= 100)", "deformability reduces Omega1",
              " > ".join(f"{r['omega1_tau']:.4f}" for r in high), "monotonic", decreasing),
        Check("speed-omega1-sp4", "analytic Omega1 (A_b from eq. beatampl_sp; measured v, xi_R,F) / simulation, Sp^4 <= 1000",
              "closely match", f"max deviation {dev:.0%}", "20 %", dev < 0.20,
              f"with the measured peak-to-peak A_b: {dev_p:.0%}"),
    ]
    if low and len(low) >= 2:
        checks.insert(1, Check("speed-omega1-sp4", f"plateau of Omega1 for Sp -> 0 (Sp^4 {low[0]['sp4']:g} vs {low[-1]['sp4']:g})",
                               "finite limit", f"change {plateau:.1%}", "2 %", plateau < 0.02))
    return checks


def friction_make(cfg, points, results, out: Path):
    plt = pyplot()
    rows = sp4_table(cfg, results)
    for r in rows:
        r["l_eff_cubed"] = r["l_eff"] ** 3
        r["l_eff_cubed_from_ab"] = (1.0 - math.pi**2 * r["amplitude_b"] ** 2) ** 3
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    _scatter(ax, rows, "xi_rf_over_rod")
    k = _sorted_kappa(rows)
    ax.plot([r["sp4"] for r in k], [r["l_eff_cubed"] for r in k], **THEORY_STYLE,
            label="(L_eff / L)^3, L_eff the mean end-to-end length")
    ax.plot([r["sp4"] for r in k], [r["l_eff_cubed_from_ab"] for r in k], color="tab:purple", ls="-.",
            label="(1 - pi^2 (A_b/L)^2)^3 (paper, leading order)")
    ax.axhline(1.0, color="0.6", lw=0.8, ls=":")
    ax.set_xlabel("Sp^4 = L^4 xi_perp omega / kappa")
    ax.set_ylabel("xi_R,F / xi_R,rod")
    ax.set_title("Rotational friction of the beating flagellum")
    ax.legend(fontsize=8)
    save(fig, out / "friction-sp4.png", cfg)
    write_csv(out / "friction-sp4.csv", [{k_: r[k_] for k_ in ("combination", "sp4", "xi_rf_over_rod", "l_eff", "l_eff_cubed",
                                                                "l_eff_cubed_from_ab", "amplitude_b")} for r in rows])
    below = all(r["xi_rf_over_rod"] < 1 for r in rows)
    high = [r for r in k if r["sp4"] >= 100]
    increasing = all(b["xi_rf_over_rod"] > a["xi_rf_over_rod"] for a, b in zip(high, high[1:]))
    prop = [r["xi_rf_over_rod"] / r["l_eff_cubed"] for r in k]
    dev = max(prop) / min(prop) - 1.0
    return [
        Check("friction-sp4", "xi_R,F < xi_R,rod (beating flagellum less extended)", "xi_R,F < xi_R,rod",
              f"{min(r['xi_rf_over_rod'] for r in rows):.3f} .. {max(r['xi_rf_over_rod'] for r in rows):.3f}", "< 1", below),
        Check("friction-sp4", "xi_R,F / xi_R,rod increases with Sp^4 (Sp^4 >= 100)", "increases with Sp^4",
              " < ".join(f"{r['xi_rf_over_rod']:.3f}" for r in high), "monotonic", increasing),
        Check("friction-sp4", "xi_R,F proportional to L_eff^3: spread of xi_R,F / (xi_R,rod (L_eff/L)^3)", "xi_R,F ~ L_eff^3",
              f"{min(prop):.3f} .. {max(prop):.3f} ({dev:.0%})", "15 %", dev < 0.15, f"over Sp^4 {k[0]['sp4']:g}..{k[-1]['sp4']:g}"),
    ]


def _theta_sp4s(cfg):
    return cfg.pick((10.0, 100.0, 1000.0, 3000.0), (100.0, 3000.0))


def theta_sp4_points(cfg: Config):
    return [angles_point(cfg, cfg.angles(), comoving(ALPHA, **{"flagellum.sp4": s}), beats=SP4_BEATS, transient=SP4_TRANSIENT)
            for s in _theta_sp4s(cfg)]


def theta_sp4_make(cfg, points, results, out: Path):
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(9.5, 4.8))
    th = np.linspace(-math.pi, math.pi, 200)
    rows, worst, amps = [], 0.0, []
    for s, r, col in zip(_theta_sp4s(cfg), results, colors(len(results))):
        w0, a, b = fit_offset_cosine(r["theta_mid"], r["omega"])
        amps.append(a)
        worst = max(worst, abs(w0))
        t = wrap(r["theta_mid"])
        order = np.argsort(t)
        ax.plot(t[order], np.asarray(r["omega"])[order], "o", color=col, ms=4, label=f"Sp^4 = {s:g}")
        ax.plot(th, w0 + a * np.cos(th) + b * np.sin(th), color=col, ls="--", lw=1.1)
        for ti, wi in zip(t, r["omega"]):
            rows.append({"sp4": s, "theta_mid": float(ti), "omega_tau": wi, "fit_omega0": w0, "fit_omega1_alpha": a,
                         "omega1_tau": a / ALPHA})
    label_omega_theta(ax, "fit Omega0 + Omega1 alpha cos(theta)",
                      f"Rotation rate against orientation at several Sp^4 (C0 = 0, alpha = {ALPHA})")
    save(fig, out / "omega-theta-sp4.png", cfg)
    write_csv(out / "omega-theta-sp4.csv", rows)
    shrinking = all(b < a for a, b in zip(amps, amps[1:]))
    ref = max(abs(a) for a in amps)
    return [
        Check("omega-theta-sp4", "Omega(theta) scales down with Sp^4, without an offset", "magnitude decreases at minima and maxima",
              f"Omega1 tau {' > '.join(f'{a / ALPHA:.4f}' for a in amps)}; |offset| <= {worst / ref:.1%} of the largest amplitude",
              "offset < 2 %, decreasing", shrinking and worst / ref < 0.02),
    ]


FIGURES = [
    Figure("amplitude-sp4", "beat amplitude against Sp^4 with the analytic curve", sp4_points, amplitude_sp4_make),
    Figure("speed-omega1-sp4", "speed and Omega1 against Sp^4: one master curve", sp4_points, master_make),
    Figure("omega-theta-sp4", "Omega(theta) at several Sp^4", theta_sp4_points, theta_sp4_make),
    Figure("friction-sp4", "rotational friction xi_R,F / xi_R,rod against Sp^4", sp4_points, friction_make),
]
