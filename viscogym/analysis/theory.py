"""Analytic results from the viscotaxis paper (Anand, Elgeti, Gompper) and its classical references.

Everything here is pure numpy (``scipy.special.j0`` is imported lazily by :func:`sine_generated_speed`
only). Units follow docs/conventions.md: lengths in the contour length L, times in the beat period tau,
angles in radians, unless a parameter name says otherwise (``*_l`` means "in units of 1/L or L" as the
symbol requires). ``friction_ratio`` is always xi_perp / xi_par (1.81 by default in the project, 2 for the
slender-rod limit), so g = friction_ratio - 1 and xi_par / xi_perp = 1 / friction_ratio.

Sign conventions (docs/conventions.md): the gradient points along +y, theta is the angle of the polarity P from
+x, Omega > 0 is an anticlockwise rotation. For the self-propelled-particle (SPP) model
``dtheta/dt = Omega0 + Omega1 alpha cos(theta)`` the drift per cycle is along x, perpendicular to the
gradient.

Notes on the paper text found while writing this module (the formulas implemented are the correct ones):

* eq. (density) prints rho(y) = L / (A_b^2 - y^2); the time-averaged projected density of a sine wave is
  L / (pi sqrt(A_b^2 - y^2)). Only the latter gives the paper's T_A = alpha v xi_par A_b^2 L / 2.
* after eq. (beatampl_sp) the paper states |h0|/L = pi^2 lambda C0 L / 4 for Sp -> 0; the equation itself
  gives |h0|/L = (C0 L) / (qL)^2 = (C0 L) / (4 pi^2) for lambda = L, i.e. A_b = Ac / q^2.
* the pitch formula is an interpolation, exact to first order in eps = Omega1 alpha / Omega0 (sign
  included); the exact SPP drift is :func:`pitch_exact`, larger by 2 / (1 + sqrt(1 - eps^2)),
  i.e. twice the paper value as |eps| -> 1.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

PAPER_OMEGA1_TAU = 0.02196
"""The paper's Omega1 tau: symmetric beat, Sp^4 = 100, N about 50 (its figure "Quantifying
viscotactic behaviour"); Omega = Omega1 alpha cos theta."""

__all__ = [
    "gray_hancock_speed",
    "sine_generated_speed",
    "small_amplitude_beat",
    "beat_amplitude_vs_sp4",
    "phase_lag_vs_sp4",
    "rod_rotational_drag",
    "rod_rotational_drag_continuum",
    "omega_analytic",
    "omega_theta",
    "FixedPoints",
    "fixed_points",
    "cycle_period",
    "pitch",
    "pitch_exact",
    "spp_trajectory",
    "spp_pitch_numeric",
]


# ----------------------------------------------------------------------------------------------------
# Swimming speed of a beating filament (resistive-force theory)
# ----------------------------------------------------------------------------------------------------
def gray_hancock_speed(amplitude_b, omega, q, friction_ratio):
    """Gray-Hancock small-amplitude speed U = g A_b^2 omega q / 2, g = friction_ratio - 1 [L/tau for A_b in L, omega in 1/tau, q in 1/L]."""
    g = np.asarray(friction_ratio, dtype=float) - 1.0
    # Magnitude of the speed; the swimmer moves opposite to the wave (bead 0 ahead). Positive for
    # friction_ratio > 1 and omega, q > 0.
    return 0.5 * g * np.asarray(amplitude_b, dtype=float) ** 2 * np.abs(omega) * np.abs(q)


def sine_generated_speed(theta0, omega, q, friction_ratio):
    """Infinite sine-generated filament (tangent angle theta0 cos(qs - omega t)), full RFT: U = (omega/q) J0(theta0) gS/(1+gS) [L/tau; theta0 in rad, q in 1/L]."""
    from scipy.special import j0  # lazy: scipy is only needed here

    theta0 = np.asarray(theta0, dtype=float)
    g = np.asarray(friction_ratio, dtype=float) - 1.0
    s = 0.5 * (1.0 - j0(2.0 * theta0))  # <sin^2(theta)> over one wavelength
    return (np.abs(omega) / np.abs(q)) * j0(theta0) * g * s / (1.0 + g * s)


def small_amplitude_beat(ac, q):
    """Beat amplitude of a stiff filament with curvature wave Ac sin(qs - omega t): A_b = Ac / q^2 [L for Ac in 1/L, q in 1/L]."""
    return np.asarray(ac, dtype=float) / np.asarray(q, dtype=float) ** 2


# ----------------------------------------------------------------------------------------------------
# Elasticity: beat amplitude and phase lag against sperm number (paper eqs. ampli_complex, beatampl_sp)
# ----------------------------------------------------------------------------------------------------
def beat_amplitude_vs_sp4(ac_l, q_l, sp4):
    """Elastic beat amplitude |h0|/L = (qL)^2 (Ac L) / sqrt((qL)^8 + Sp^8) [dimensionless; ac_l = Ac L, q_l = qL, sp4 = Sp^4]."""
    q_l = np.asarray(q_l, dtype=float)
    sp4 = np.asarray(sp4, dtype=float)
    return q_l**2 * np.asarray(ac_l, dtype=float) / np.sqrt(q_l**8 + sp4**2)


def phase_lag_vs_sp4(q_l, sp4):
    """Phase lag phi of the beat behind the curvature wave, sin(phi) = Sp^4 / sqrt((qL)^8 + Sp^8) [rad, in [0, pi/2) for Sp^4 >= 0]."""
    # arctan2 is the same angle as arcsin(Sp^4/sqrt(...)) for Sp^4 >= 0 but is accurate near pi/2.
    q_l = np.asarray(q_l, dtype=float)
    return np.arctan2(np.asarray(sp4, dtype=float), q_l**4)


# ----------------------------------------------------------------------------------------------------
# Rotational drag of a straight rod about its centre
# ----------------------------------------------------------------------------------------------------
def rod_rotational_drag(xi_bead, b, n):
    """Discrete straight rod of n beads spacing b about its centre: xi_R = xi_bead b^2 n (n^2 - 1) / 12 [torque per angular velocity; xi_bead per bead]."""
    n = np.asarray(n, dtype=float)
    return np.asarray(xi_bead, dtype=float) * np.asarray(b, dtype=float) ** 2 * n * (n**2 - 1.0) / 12.0


def rod_rotational_drag_continuum(xi_perp, length):
    """Continuum straight rod about its centre: xi_R,rod = xi_perp L^3 / 12 [xi_perp per unit length, length in L]."""
    return np.asarray(xi_perp, dtype=float) * np.asarray(length, dtype=float) ** 3 / 12.0


# ----------------------------------------------------------------------------------------------------
# Viscotactic rotation rate (paper eqs. omegaanalytical, omegaanalytical_corr, twoomega)
# ----------------------------------------------------------------------------------------------------
def omega_analytic(speed, amplitude_b, length, friction_ratio, alpha, theta, friction_correction=1.0):
    """Analytic rotation rate Omega = 6 (v/L)(xi_par/xi_perp)(A_b/L)^2 alpha cos(theta) * xi_R,rod/xi_R,F [1/tau; v in L/tau, A_b and length in L, alpha per L]."""
    # friction_correction = xi_R,rod / xi_R,F (eq. omegaanalytical_corr); 1.0 gives eq. omegaanalytical.
    length = np.asarray(length, dtype=float)
    return (
        6.0
        * (np.asarray(speed, dtype=float) / length)
        / np.asarray(friction_ratio, dtype=float)
        * (np.asarray(amplitude_b, dtype=float) / length) ** 2
        * np.asarray(alpha, dtype=float)
        * np.cos(theta)
        * np.asarray(friction_correction, dtype=float)
    )


def omega_theta(theta, omega0, omega1, alpha):
    """Rotation rate against orientation Omega(theta) = Omega0 + Omega1 alpha cos(theta) [units of omega0, omega1*alpha; theta in rad]."""
    return np.asarray(omega0, dtype=float) + np.asarray(omega1, dtype=float) * np.asarray(alpha, dtype=float) * np.cos(theta)


@dataclass(frozen=True)
class FixedPoints:
    """Fixed points of dtheta/dt = Omega0 + Omega1 alpha cos(theta) [angles in rad, in (-pi, pi]]."""

    exists: bool
    stable: float | None
    unstable: float | None
    marginal: float | None = None  # the half-stable saddle-node point when |Omega0| == |Omega1 alpha| != 0


def fixed_points(omega0, omega1, alpha):
    """Stable/unstable orientations with cos(theta*) = -Omega0/(Omega1 alpha), if |Omega0| < |Omega1 alpha| [rad, in (-pi, pi]]."""
    # dOmega/dtheta = -Omega1 alpha sin(theta): the stable point has Omega1 alpha sin(theta*) > 0.
    # Omega0 = Omega1 alpha = 0 (every angle fixed) is reported as exists=False.
    w0 = float(omega0)
    w1a = float(omega1) * float(alpha)
    if abs(w0) < abs(w1a):
        base = math.acos(-w0 / w1a)  # in (0, pi) strictly
        if w1a > 0:
            return FixedPoints(True, base, -base)
        return FixedPoints(True, -base, base)
    if w1a != 0.0 and abs(w0) == abs(w1a):
        marginal = math.pi if -w0 / w1a < 0 else 0.0
        return FixedPoints(False, None, None, marginal)
    return FixedPoints(False, None, None)


def _rotating_cycle(omega0, omega1, alpha):
    """(Omega0, Omega1 alpha, eps = Omega1 alpha / Omega0); ValueError unless |Omega0| > |Omega1 alpha|."""
    w0 = float(omega0)
    w1a = float(omega1) * float(alpha)
    if abs(w0) <= abs(w1a):
        raise ValueError(
            f"no rotating cycle: need |omega0| > |omega1*alpha|, got omega0={omega0!r}, "
            f"omega1={omega1!r}, alpha={alpha!r} (|omega1*alpha|={abs(w1a)!r})"
        )
    return w0, w1a, w1a / w0


def cycle_period(omega0, omega1, alpha):
    """Period of the rotating SPP state Delta T = 2 pi / sqrt(Omega0^2 - (Omega1 alpha)^2) [tau if Omega in 1/tau]."""
    w0, w1a, _ = _rotating_cycle(omega0, omega1, alpha)
    return 2.0 * math.pi / math.sqrt(w0 * w0 - w1a * w1a)


def pitch(speed, omega0, omega1, alpha):
    """Paper's pitch approximation P = -v Omega1 alpha pi / (Omega0 |Omega0| sqrt(1 - eps^2)), eps = Omega1 alpha/Omega0 [L for v in L/tau, Omega in 1/tau].

    P is the signed drift per cycle along x (perpendicular to the gradient, which points along +y).
    The sign agrees with the integrated SPP model: first-order perturbation theory and the exact drift
    (:func:`pitch_exact`) are both -v pi eps / |Omega0| + O(eps^3). The magnitude is an interpolation:
    exact / paper = 2 / (1 + sqrt(1 - eps^2)), i.e. +1 % at eps = 0.2, +11 % at 0.6, +39 % at 0.9, and a
    factor 2 as |eps| -> 1, where both diverge as 1/sqrt(1 - eps^2).
    """
    w0, w1a, eps = _rotating_cycle(omega0, omega1, alpha)
    return -float(speed) * w1a * math.pi / (w0 * abs(w0) * math.sqrt(1.0 - eps * eps))


def pitch_exact(speed, omega0, omega1, alpha):
    """Exact SPP drift per cycle along x, (2 pi v / (|Omega0| eps)) (1 - 1/sqrt(1 - eps^2)), eps = Omega1 alpha/Omega0 [L for v in L/tau]."""
    # Delta x = (v/|Omega0|) int_0^{2pi} cos(t) / (1 + eps cos(t)) dt; Delta y = 0 exactly by symmetry.
    w0, w1a, eps = _rotating_cycle(omega0, omega1, alpha)
    v = float(speed)
    if eps == 0.0:
        return 0.0
    root = math.sqrt(1.0 - eps * eps)
    # 1 - 1/root written without cancellation: (root - 1)/root = -eps^2 / (root (1 + root))
    return (2.0 * math.pi * v / (abs(w0) * eps)) * (-(eps * eps) / (root * (1.0 + root)))


# ----------------------------------------------------------------------------------------------------
# Self-propelled-particle model (paper eqs. abptheta, apbposition), RK4 in numpy
# ----------------------------------------------------------------------------------------------------
def _spp_rhs(state, omega0, w1a, speed):
    theta = state[0]
    return np.array([omega0 + w1a * math.cos(theta), speed * math.cos(theta), speed * math.sin(theta)])


def spp_trajectory(omega0, omega1, alpha, speed, theta_init, t_end, dt):
    """RK4 integration of dtheta/dt = Omega0 + Omega1 alpha cos(theta), dr/dt = v (cos, sin) from r = 0; returns (t, x, y, theta) [tau, L, L, rad].

    dt is an upper bound: the step used is t_end / ceil(t_end / dt), so that t[-1] == t_end exactly.
    theta is not wrapped.
    """
    t_end = float(t_end)
    dt = float(dt)
    if dt <= 0.0:
        raise ValueError(f"dt must be positive, got dt={dt!r}")
    if t_end < 0.0:
        raise ValueError(f"t_end must be non-negative, got t_end={t_end!r}")
    n = max(1, int(math.ceil(t_end / dt - 1e-9))) if t_end > 0.0 else 0
    h = t_end / n if n else 0.0
    w0 = float(omega0)
    w1a = float(omega1) * float(alpha)
    v = float(speed)
    out = np.empty((n + 1, 3))
    s = np.array([float(theta_init), 0.0, 0.0])
    out[0] = s
    for i in range(n):
        k1 = _spp_rhs(s, w0, w1a, v)
        k2 = _spp_rhs(s + 0.5 * h * k1, w0, w1a, v)
        k3 = _spp_rhs(s + 0.5 * h * k2, w0, w1a, v)
        k4 = _spp_rhs(s + h * k3, w0, w1a, v)
        s = s + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        out[i + 1] = s
    t = np.linspace(0.0, t_end, n + 1)
    return t, out[:, 1].copy(), out[:, 2].copy(), out[:, 0].copy()


def spp_pitch_numeric(omega0, omega1, alpha, speed, theta_init=0.0, dt=None):
    """Drift (dx, dy) over exactly one cycle_period of the RK4-integrated SPP model [L for v in L/tau]; dt defaults to period/2000."""
    period = cycle_period(omega0, omega1, alpha)  # raises ValueError when there is no cycle
    if dt is None:
        dt = period / 2000.0
    _, x, y, _ = spp_trajectory(omega0, omega1, alpha, speed, theta_init, period, dt)
    return float(x[-1] - x[0]), float(y[-1] - y[0])


# ------------------------------------------------------------------ the absolute gradient (y*)
# In a linear (absolute) gradient eta = eta0 + G y the relative gradient alpha = L G / eta = L / u
# falls with u = eta / (L G) (L), the distance above the zero of eta. The SPP with constant rates,
#     dtheta/dt = Omega0 + Omega1 (L / u) cos(theta),    du/dt = v sin(theta),
# gives d(cos theta)/du + (b / u) cos(theta) = -a / L (a = Omega0 L / v, b = Omega1 L / v), a linear
# equation whose integral is conserved along every path (u in L):
#     C = u^b cos(theta) + a u^(b+1) / ((b + 1) L).
# So there is no attractor: the fixed point theta = pi, u* = L Omega1 / Omega0 (the paper's y*,
# eta(y*) = L G Omega1 / Omega0) is a centre, and a swimmer swims the closed level curve of its C.

def penetration_ab(omega0, omega1, speed) -> tuple[float, float]:
    """(a, b) = (Omega0 L / v, Omega1 L / v) of the SPP (rates in rad / tau, speed in L / tau; Omega0 and
    Omega1 of the same sign for the fixed point to exist: the signs are the caller's)."""
    return abs(omega0) / speed, abs(omega1) / speed


def penetration_invariant(theta, u, a: float, b: float):
    """C(theta, u) = u^b cos(theta) + a u^(b+1) / (b + 1), conserved by the SPP in an absolute
    gradient (u in L above the zero of eta; theta from the direction across the gradient, so that
    theta = pi/2 heads up it and the fixed point is at theta = pi)."""
    u = np.asarray(u, dtype=float)
    return u ** b * np.cos(theta) + a * u ** (b + 1.0) / (b + 1.0)


def penetration_depth(u0: float, theta0: float, a: float, b: float) -> float:
    """The highest u (L) on the level curve of C through (theta0, u0): the largest root of
    a u^(b+1) / (b + 1) - u^b = C (where cos theta = -1), by bisection above max(u0, u*). A negative
    a (Omega0 of the other sign) is the mirror image, theta -> pi - theta."""
    if a < 0.0:
        return penetration_depth(u0, math.pi - theta0, -a, b)
    c = float(penetration_invariant(theta0, u0, a, b))

    def f(u):
        return a * u ** (b + 1.0) / (b + 1.0) - u ** b - c

    lo = max(u0, b / a)
    hi = 2.0 * lo + 2.0 * (b + 1.0) / a
    while f(hi) < 0.0:
        hi *= 2.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if f(mid) < 0.0 else (lo, mid)
    return 0.5 * (lo + hi)


def spp_absolute_gradient(a: float, b: float, u0: float, theta0: float, t_end: float, dt: float) -> np.ndarray:
    """(t, theta, u) of the constant-rate SPP in an absolute gradient, in units of L / v for time (RK4 at
    step dt, stopped where u falls below 1e-6 L): the independent check of the invariant."""
    def rhs(s):
        return np.array([a + b * math.cos(s[0]) / s[1], math.sin(s[0])])

    n = int(round(t_end / dt))
    out = np.empty((n + 1, 3))
    s = np.array([theta0, u0], dtype=float)
    out[0] = (0.0, *s)
    for i in range(n):
        k1 = rhs(s)
        k2 = rhs(s + 0.5 * dt * k1)
        k3 = rhs(s + 0.5 * dt * k2)
        k4 = rhs(s + dt * k3)
        s = s + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        out[i + 1] = ((i + 1) * dt, *s)
        if s[1] < 1e-6:
            return out[: i + 2]
    return out


def penetration_depth_local(u0: float, theta0: float, rates, du: float = 0.01) -> float:
    """The highest u (L) of a swimmer whose rates follow the local viscosity, ``rates(u) -> (Omega0,
    Omega1, v)``: the same linear equation d(cos theta)/du = -(Omega0 + Omega1 cos(theta) / u) / v, now
    with u-dependent coefficients, integrated (RK4 in u, step ``du`` L) from (theta0, u0) up to where
    |cos theta| reaches 1 (the swimmer heads across the gradient and turns back). theta0 must head up
    (sin theta0 > 0); the drift angle is neglected."""
    def slope(u, c):
        w0, w1, v = rates(u)
        return -(w0 + w1 * c / u) / v

    u, c = float(u0), math.cos(theta0)
    while abs(c) < 1.0 and u < 1e6:
        k1 = slope(u, c)
        k2 = slope(u + 0.5 * du, c + 0.5 * du * k1)
        k3 = slope(u + 0.5 * du, c + 0.5 * du * k2)
        k4 = slope(u + du, c + du * k3)
        c_new = c + du / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        if abs(c_new) >= 1.0:                       # the crossing, by linear interpolation
            return u + du * (math.copysign(1.0, c_new) - c) / (c_new - c)
        u, c = u + du, c_new
    return u
