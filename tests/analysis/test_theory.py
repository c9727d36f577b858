"""viscogym.analysis.theory against independent references: limits, quadrature, direct sums, the
linear filament equation solved directly, and exact ODE solutions."""

import math

import numpy as np
import pytest
from scipy.integrate import quad

from viscogym.analysis import theory as th

TWO_PI = 2.0 * math.pi
FR = 1.81  # xi_perp / xi_par, docs/conventions.md default


# ------------------------------------------------------------------------------------------ swimming speed
def test_sine_generated_reduces_to_gray_hancock_small_amplitude():
    q = TWO_PI  # lambda = L
    omega = TWO_PI  # tau = 1
    theta0 = 0.01
    ac = theta0 * q  # tangent angle theta0 cos(qs) <-> curvature amplitude Ac = theta0 q
    a_b = ac / q**2
    u_sg = th.sine_generated_speed(theta0, omega, q, FR)
    u_gh = th.gray_hancock_speed(a_b, omega, q, FR)
    assert u_sg > 0 and u_gh > 0
    assert abs(u_sg / u_gh - 1.0) < 1e-3
    # and the ratio tends to 1 as theta0 -> 0 (the correction is O(theta0^2))
    r2 = th.sine_generated_speed(2 * theta0, omega, q, FR) / th.gray_hancock_speed(4 * a_b, omega, q, FR)
    assert abs(r2 - 1.0) > abs(u_sg / u_gh - 1.0)


def _rft_force_balance_speed(theta0, omega, q, friction_ratio):
    """Speed of an infinite filament with tangent angle theta0 cos(phi) from the x force balance, by quadrature.

    Lab velocity of material: u = W e_x - c t with c = omega/q (wave speed along arclength), W the shape's
    x velocity; force-free along x over one wavelength; swimming speed U = c <cos theta> - W.
    """
    c = omega / q
    xi_par, xi_perp = 1.0, friction_ratio

    def avg(f):
        return quad(lambda p: f(theta0 * math.cos(p)), 0.0, TWO_PI, limit=200)[0] / TWO_PI

    mean_cos = avg(math.cos)
    # F_x(W) = xi_par (W cos - c) cos + xi_perp W sin^2, linear in W
    a = avg(lambda t: xi_par * math.cos(t) ** 2 + xi_perp * math.sin(t) ** 2)
    b = avg(lambda t: xi_par * c * math.cos(t))
    w = b / a
    return c * mean_cos - w


@pytest.mark.parametrize("theta0", [0.3, 0.8, 1.3])
def test_sine_generated_speed_matches_rft_quadrature(theta0):
    for fr in (FR, 2.0):
        ref = _rft_force_balance_speed(theta0, TWO_PI, TWO_PI, fr)
        assert th.sine_generated_speed(theta0, TWO_PI, TWO_PI, fr) == pytest.approx(ref, rel=1e-9)


def test_small_amplitude_beat_matches_integrated_shape():
    # integrate a small curvature wave Ac sin(qs) twice and measure half the peak-to-peak excursion
    q = TWO_PI
    ac = 0.01 * q
    s = np.linspace(0.0, 4.0, 40001)
    tangent = -(ac / q) * np.cos(q * s)  # d(tangent angle)/ds = Ac sin(qs)
    ds = s[1] - s[0]
    y = np.concatenate([[0.0], np.cumsum(0.5 * (np.sin(tangent[1:]) + np.sin(tangent[:-1])) * ds)])
    half_p2p = 0.5 * (y.max() - y.min())
    assert half_p2p == pytest.approx(th.small_amplitude_beat(ac, q), rel=1e-3)


# ------------------------------------------------------------------------------------------ elasticity
def test_beat_amplitude_small_sp_limit():
    ac_l, q_l = 6.28, TWO_PI
    stiff = ac_l / q_l**2
    assert th.beat_amplitude_vs_sp4(ac_l, q_l, 0.0) == pytest.approx(stiff, rel=1e-12)
    assert th.beat_amplitude_vs_sp4(ac_l, q_l, 1e-3) == pytest.approx(stiff, rel=1e-9)
    # monotone decrease with Sp^4
    sp4 = np.array([0.0, 10.0, 100.0, 1e3, 1e4])
    amp = th.beat_amplitude_vs_sp4(ac_l, q_l, sp4)
    assert np.all(np.diff(amp) < 0)


@pytest.mark.parametrize("sp4", [1.0, 100.0, 1558.5, 1e4])
def test_beat_amplitude_and_phase_match_linear_filament_equation(sp4):
    """Solve xi_perp h_t = -kappa (h_xxxx - C_xx) for a travelling wave directly, in dimensional units."""
    length, xi_perp, omega = 2.0, 3.0, 5.0
    kappa = length**4 * xi_perp * omega / sp4
    q = 3.0 * TWO_PI / length
    c_bar = 0.7
    # h = h0 exp(i(qx - omega t)), C = c_bar exp(i(qx - omega t)):
    # -i omega xi h0 = -kappa (q^4 h0 + q^2 c_bar)
    h0 = -kappa * q**2 * c_bar / (kappa * q**4 - 1j * omega * xi_perp)
    amp = th.beat_amplitude_vs_sp4(c_bar * length, q * length, sp4)
    assert amp == pytest.approx(abs(h0) / length, rel=1e-12)
    # the beat's curvature h_xx = -q^2 h goes as exp(i(qx - omega t + phi)): it lags the spontaneous
    # curvature wave by the time delay phi/omega >= 0
    lag = np.angle(-(q**2) * h0 / c_bar)
    phi = th.phase_lag_vs_sp4(q * length, sp4)
    assert phi == pytest.approx(lag, abs=1e-12)
    assert 0.0 <= phi < math.pi / 2


def test_phase_lag_limits():
    assert th.phase_lag_vs_sp4(TWO_PI, 0.0) == 0.0
    assert th.phase_lag_vs_sp4(TWO_PI, 1e12) == pytest.approx(math.pi / 2, abs=1e-8)
    sp4 = 100.0
    assert math.sin(th.phase_lag_vs_sp4(TWO_PI, sp4)) == pytest.approx(sp4 / math.sqrt(TWO_PI**8 + sp4**2))


# ------------------------------------------------------------------------------------------ rod drag
@pytest.mark.parametrize("n", [2, 3, 10, 31, 50])
def test_rod_rotational_drag_direct_sum(n):
    xi_bead, b = 0.37, 0.11
    d = (np.arange(n) - (n - 1) / 2.0) * b
    assert th.rod_rotational_drag(xi_bead, b, n) == pytest.approx(np.sum(xi_bead * d**2), rel=1e-12)


def test_rod_rotational_drag_continuum_limit():
    xi_perp, length = 1.3, 2.0
    cont = th.rod_rotational_drag_continuum(xi_perp, length)
    # direct integral int_{-L/2}^{L/2} xi_perp s^2 ds
    assert cont == pytest.approx(quad(lambda s: xi_perp * s * s, -length / 2, length / 2)[0], rel=1e-12)
    n = 2001
    b = length / (n - 1)
    assert th.rod_rotational_drag(xi_perp * b, b, n) == pytest.approx(cont, rel=2e-3)


# ------------------------------------------------------------------------------------------ Omega estimate
def test_omega_analytic_equals_torque_balance_by_quadrature():
    """T_A = <int y xi_par v alpha y dx>_t for y = A_b sin(qx - omega t), balanced by xi_perp L^3/12."""
    v, a_b, length, alpha = 0.05, 0.16, 1.0, 0.4
    xi_perp = 1.0
    xi_par = xi_perp / FR
    q, omega = TWO_PI / length, TWO_PI
    nt, nx = 64, 400
    t = np.arange(nt) / nt * (TWO_PI / omega)
    x = (np.arange(nx) + 0.5) / nx * length
    y = a_b * np.sin(q * x[None, :] - omega * t[:, None])
    torque = np.mean(np.sum(y * xi_par * v * alpha * y, axis=1) * (length / nx))
    omega_ref = torque / (xi_perp * length**3 / 12.0)
    assert th.omega_analytic(v, a_b, length, FR, alpha, 0.0) == pytest.approx(omega_ref, rel=1e-9)
    # angular dependence and the friction correction enter as factors
    for theta in (0.3, 1.2, math.pi / 2, 2.5, -2.0):
        assert th.omega_analytic(v, a_b, length, FR, alpha, theta, friction_correction=1.4) == pytest.approx(
            1.4 * omega_ref * math.cos(theta), rel=1e-9, abs=1e-15
        )


def test_omega_theta():
    assert th.omega_theta(0.0, 0.01, 0.02, 0.4) == pytest.approx(0.018)
    assert th.omega_theta(math.pi / 2, 0.01, 0.02, 0.4) == pytest.approx(0.01)


# ------------------------------------------------------------------------------------------ fixed points
@pytest.mark.parametrize(
    "omega0, omega1, alpha",
    [(0.0, 0.02196, 0.4), (0.004, 0.02196, 0.4), (-0.006, 0.02196, 0.4), (0.003, 0.02196, -0.4), (-0.008, -0.02, 0.5)],
)
def test_fixed_points_zero_and_stability(omega0, omega1, alpha):
    fp = th.fixed_points(omega0, omega1, alpha)
    assert fp.exists
    h = 1e-6
    for ang in (fp.stable, fp.unstable):
        assert -math.pi < ang <= math.pi
        assert th.omega_theta(ang, omega0, omega1, alpha) == pytest.approx(0.0, abs=1e-14)

    def deriv(a):
        return (th.omega_theta(a + h, omega0, omega1, alpha) - th.omega_theta(a - h, omega0, omega1, alpha)) / (2 * h)

    assert deriv(fp.stable) < 0
    assert deriv(fp.unstable) > 0
    # the integrated orientation dynamics relaxes onto the stable point from near the unstable one
    _, _, _, theta = th.spp_trajectory(omega0, omega1, alpha, 0.0, fp.unstable + 0.05, 4000.0, 2.0)
    wrapped = math.atan2(math.sin(theta[-1]), math.cos(theta[-1]))
    assert wrapped == pytest.approx(fp.stable, abs=1e-4)


def test_fixed_points_c0_zero_points_up_gradient():
    fp = th.fixed_points(0.0, 0.02196, 0.4)
    assert fp.stable == pytest.approx(math.pi / 2)
    assert fp.unstable == pytest.approx(-math.pi / 2)


def test_no_fixed_points_in_rotating_regime():
    fp = th.fixed_points(0.02, 0.02196, 0.4)
    assert not fp.exists and fp.stable is None and fp.unstable is None
    assert np.all(th.omega_theta(np.linspace(-math.pi, math.pi, 1001), 0.02, 0.02196, 0.4) > 0)


# ------------------------------------------------------------------------------------------ SPP cycle
@pytest.mark.parametrize("omega0, omega1, alpha", [(0.05, 0.02196, 0.4), (-0.03, 0.02196, 0.4), (0.1, -0.5, 0.19)])
def test_cycle_period_matches_quadrature(omega0, omega1, alpha):
    ref = abs(quad(lambda t: 1.0 / (omega0 + omega1 * alpha * math.cos(t)), 0.0, TWO_PI, limit=200)[0])
    assert th.cycle_period(omega0, omega1, alpha) == pytest.approx(ref, rel=1e-10)


def test_cycle_period_and_pitch_raise_without_cycle():
    for f in (th.cycle_period, lambda *a: th.pitch(1.0, *a), lambda *a: th.spp_pitch_numeric(*a, 1.0)):
        with pytest.raises(ValueError, match="omega0"):
            f(0.005, 0.02196, 0.4)
        with pytest.raises(ValueError, match="alpha"):
            f(0.02196 * 0.4, 0.02196, 0.4)


def test_spp_trajectory_circle_exact():
    w0, v = 0.7, 0.3
    t, x, y, theta = th.spp_trajectory(w0, 0.02, 0.0, v, 0.0, 10.0, 0.01)
    assert t[-1] == 10.0
    np.testing.assert_allclose(theta, w0 * t, atol=1e-12)
    np.testing.assert_allclose(x, v / w0 * np.sin(w0 * t), atol=1e-9)
    np.testing.assert_allclose(y, v / w0 * (1 - np.cos(w0 * t)), atol=1e-9)


def test_spp_trajectory_theta_matches_analytic_solution():
    # t(theta) = 2/sqrt(w0^2 - w^2) * atan(sqrt((w0 - w)/(w0 + w)) tan(theta/2)), theta(0) = 0
    w0, w1, alpha = 0.05, 0.02196, 1.5
    w = w1 * alpha
    r = math.sqrt(w0 * w0 - w * w)
    t, _, _, theta = th.spp_trajectory(w0, w1, alpha, 1.0, 0.0, 0.45 * th.cycle_period(w0, w1, alpha), 0.5)
    ref = 2.0 * np.arctan(np.sqrt((w0 + w) / (w0 - w)) * np.tan(0.5 * r * t))
    np.testing.assert_allclose(theta, ref, atol=1e-8)


@pytest.mark.parametrize("sign0", [1.0, -1.0])
@pytest.mark.parametrize("sign1", [1.0, -1.0])
def test_spp_drift_perpendicular_to_gradient_and_matches_paper_pitch(sign0, sign1):
    v, alpha = 0.05, 0.4
    w0 = sign0 * 0.04392  # eps = Omega1 alpha / Omega0 = +-0.2
    w1 = sign1 * 0.02196
    eps = w1 * alpha / w0
    assert abs(eps) == pytest.approx(0.2)
    dx, dy = th.spp_pitch_numeric(w0, w1, alpha, v, theta_init=0.0)
    p = th.pitch(v, w0, w1, alpha)
    assert abs(dy) < 1e-6 * abs(dx)  # drift along x: perpendicular to the gradient (+y)
    assert np.sign(dx) == np.sign(p)  # the paper's sign agrees with the integrated model
    assert dx == pytest.approx(p, rel=0.05)
    # first-order perturbation theory, Delta x = -v pi eps / |Omega0|
    assert dx == pytest.approx(-v * math.pi * eps / abs(w0), rel=0.05)


@pytest.mark.parametrize("eps", [0.05, 0.2, 0.6, 0.9])
def test_pitch_exact_matches_integrated_spp_and_quadrature(eps):
    v, w0, alpha = 0.05, -0.03, 0.4
    w1 = eps * w0 / alpha
    ref = v / abs(w0) * quad(lambda t: math.cos(t) / (1 + eps * math.cos(t)), 0.0, TWO_PI, limit=200)[0]
    assert th.pitch_exact(v, w0, w1, alpha) == pytest.approx(ref, rel=1e-9)
    for theta_init in (0.0, 1.0, -2.5):  # drift per cycle is independent of the phase at which it is taken
        dx, dy = th.spp_pitch_numeric(w0, w1, alpha, v, theta_init=theta_init)
        assert dx == pytest.approx(ref, rel=1e-6)
        assert abs(dy) < 1e-6 * abs(dx)
    # the paper's interpolation under-estimates the magnitude, by 2 / (1 + sqrt(1 - eps^2)) exactly
    assert ref / th.pitch(v, w0, w1, alpha) == pytest.approx(2.0 / (1.0 + math.sqrt(1.0 - eps * eps)), rel=1e-9)


def test_published_omega1_constant():
    """The paper's Omega1 tau (Anand, Elgeti, Gompper, symmetric beat at Sp^4 = 100, N about 50)."""
    assert th.PAPER_OMEGA1_TAU == 0.02196
