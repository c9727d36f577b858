"""The swimmer against the paper and exact symmetries: Omega1 tau = 0.02196 (Anand, Elgeti, Gompper,
N about 50), Omega proportional to cos(theta) and to alpha, the C0 L = -0.0157 fixed point and the
C0 L = -0.0628 drift predicted from independent inputs (the published Omega1 and Omega0 measured in
a uniform field, which cannot see the sign of a gradient), the mirror symmetries, and the RFT speed
of a sine-generated filament. No test compares with numbers the code under test printed before.

The long runs use the implicit integrator at its default 128 steps per beat; tests/physics shows it
agrees with the paper's verlet integrator (within 1 % at N = 30, the difference being verlet's bead
mass). The N = 50 runs are shared by module-scoped fixtures and batch their start angles.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.special import j0

from tests.physics.reference import wrap
from viscogym.analysis import fits
from viscogym.analysis.measure import measure, measure_angles
from viscogym.simulation.scene import Scene, load_scene
from viscogym.simulation.swimmers import Swimmers

PAPER_OMEGA1_TAU = 0.02196          # the paper's Omega1 tau, symmetric beat, Sp^4 = 100, N about 50
TWO_PI = 2.0 * math.pi


def physics_scene(overrides: dict | None = None) -> Scene:
    """The paper's scene (N = 50, comoving alpha = 0.4) run by the implicit integrator at its default."""
    return load_scene("paper-symmetric", {"integrator.kind": "implicit", "integrator.steps_per_beat": None,
                                          **(overrides or {})})


def small_scene(overrides: dict | None = None) -> Scene:
    """N = 20, 6 beats: cheap runs for the symmetry tests."""
    return physics_scene({"flagellum.beads": 20, "run.beats": 6, "run.transient": 2, **(overrides or {})})


def _run_series(scene: Scene, theta: float, t0: float = 0.0):
    """Beat-averaged theta and beat-end centre of mass of one swimmer started at time t0 (in tau)."""
    sw = Swimmers(scene, 1)
    sw.reset(np.array([theta]), np.zeros((1, 2)))
    sw.t[:] = t0
    s = sw.advance(scene.run.beats, scene.run.samples_per_beat)
    return fits.beat_average(s.theta, s.samples_per_beat)[0], fits.beat_end_values(s.com, s.samples_per_beat)[0]


# ------------------------------------------------------------------------------ symmetries
def test_symmetric_beat_without_gradient_does_not_rotate_and_swims_head_first():
    """No gradient, C0 = 0: no rotation (the mirror x -> -x); the wave runs from bead 0 to bead N-1,
    so the swimmer moves along its polarity P = r_0 - r_{N-1} (conventions.md)."""
    scene = small_scene({"field.kind": "uniform", "field.alpha": 0.0, "flagellum.c0": 0.0})
    rows = measure_angles(scene, [0.0, 1.0, 2.5, -2.0], series=True)
    for theta0, row in zip((0.0, 1.0, 2.5, -2.0), rows):
        assert abs(row["omega_tau"]) < 1e-6
        assert row["omega1_tau"] is None
        assert row["speed"] > 0.05
        com = np.asarray(row["com_beats"])
        step = com[-1] - com[2]
        assert step @ np.array([math.cos(theta0), math.sin(theta0)]) > 0.99 * np.linalg.norm(step)


def test_mirror_y_flips_rotation_of_c0():
    """y -> -y maps (C0, theta0) to (-C0, -theta0) and Omega to -Omega (uniform field).

    The exact mirror image of the wave C0 + Ac sin(qs - omega t) is -C0 + Ac sin(qs - omega (t + tau/2)):
    the mirrored swimmer starts half a beat later and must retrace the mirror path to round-off. The
    plain scenes (same start phase) differ only by their transients, so their Omega agree closely too.
    """
    uniform = {"field.kind": "uniform", "field.alpha": 0.0}
    scene_p = small_scene({**uniform, "flagellum.c0": 0.2, "initial.theta": 0.7})
    scene_m = small_scene({**uniform, "flagellum.c0": -0.2, "initial.theta": -0.7})
    plus, minus = measure(scene_p), measure(scene_m)
    assert plus["omega_tau"] < -1e-3          # C0 > 0 turns clockwise (conventions.md: C0 < 0 anticlockwise)
    assert minus["omega_tau"] == pytest.approx(-plus["omega_tau"], rel=1e-4)
    th_p, com_p = _run_series(scene_p, 0.7)
    th_m, com_m = _run_series(scene_m, -0.7, t0=0.5)
    np.testing.assert_allclose(th_m, -th_p, rtol=0, atol=1e-9)
    np.testing.assert_allclose(com_m * [1, -1], com_p, rtol=0, atol=1e-9)
    w_p, w_m = fits.rotation_rate(th_p, 2)[0], fits.rotation_rate(th_m, 2)[0]
    assert w_m == pytest.approx(-w_p, rel=1e-9)


def test_exact_mirror_in_a_gradient_along_x():
    """Gradient along +x is invariant under y -> -y; the mirror image of the curvature wave
    C0 + Ac sin(qs - omega t) is -C0 + Ac sin(qs - omega (t + tau/2)): start it half a beat later."""
    base = {"field.kind": "comoving", "field.alpha": 0.4, "field.direction": 0.0}
    th_p, com_p = _run_series(small_scene({**base, "flagellum.c0": 0.3}), 0.4)
    th_m, com_m = _run_series(small_scene({**base, "flagellum.c0": -0.3}), -0.4, t0=0.5)
    np.testing.assert_allclose(th_m, -th_p, rtol=0, atol=1e-9)
    np.testing.assert_allclose(com_m[:, 0], com_p[:, 0], rtol=0, atol=1e-9)
    np.testing.assert_allclose(com_m[:, 1], -com_p[:, 1], rtol=0, atol=1e-9)
    assert abs(th_p[-1] - th_p[0]) > 0.01      # it does turn


def test_alpha_flip_flips_rotation():
    """alpha -> -alpha at theta0 = 0 (comoving field along +y) is the mirror y -> -y of the symmetric beat."""
    plus = measure(small_scene({"field.kind": "comoving", "field.alpha": 0.4}))
    minus = measure(small_scene({"field.kind": "comoving", "field.alpha": -0.4}))
    assert plus["omega_tau"] > 1e-3                         # positive viscotaxis at this N too
    assert minus["omega_tau"] == pytest.approx(-plus["omega_tau"], rel=1e-2)   # same start phase
    # the exact mirror image: the sign-flipped wave is the same wave half a beat later
    scene_p = small_scene({"field.kind": "comoving", "field.alpha": 0.4})
    scene_m = small_scene({"field.kind": "comoving", "field.alpha": -0.4})
    th_p, com_p = _run_series(scene_p, 0.0)
    th_m, com_m = _run_series(scene_m, 0.0, t0=0.5)
    np.testing.assert_allclose(th_m, -th_p, rtol=0, atol=1e-9)
    np.testing.assert_allclose(com_m[:, 1], -com_p[:, 1], rtol=0, atol=1e-9)
    w_p = fits.rotation_rate(th_p, 2)[0]
    w_m = fits.rotation_rate(th_m, 2)[0]
    assert w_m == pytest.approx(-w_p, rel=1e-9)


# --------------------------------------------------------------- paper parameters, N = 50
PAPER_ANGLES = (0.0, math.pi / 3, 2 * math.pi / 3, math.pi)


@pytest.fixture(scope="module")
def paper_angles():
    """Omega at the four start angles, alpha = 0.4, N = 50, C0 = 0: one batch."""
    scene = physics_scene({"run.beats": 12, "run.transient": 2})
    assert scene.flagellum.beads == 50 and scene.field.alpha == 0.4 and scene.flagellum.c0 == 0.0
    return measure_angles(scene, PAPER_ANGLES, series=True)


@pytest.fixture(scope="module")
def alpha_runs(paper_angles):
    """Omega at theta0 in {0, pi} for alpha in {0.1, 0.2, 0.4} (0.4 from paper_angles)."""
    runs = {0.4: [paper_angles[0], paper_angles[-1]]}
    for alpha in (0.1, 0.2):
        scene = physics_scene({"field.alpha": alpha, "run.beats": 12, "run.transient": 2})
        runs[alpha] = measure_angles(scene, [0.0, math.pi], series=True)
    return runs


def test_paper_omega1_and_positive_viscotaxis(paper_angles):
    """Omega1 tau at theta0 = 0 and pi against the paper's 0.02196, to what the code achieves.

    docs/numerics.md: the converged N = 50 value is 0.15 % below the paper, and the default 128 steps
    per beat add +0.51 %, so 0.02196 x 0.9985 x 1.0051 is expected; tolerance 0.5 %: the 10-beat fit
    after a 2-beat transient moves Omega1 by up to 0.3 % with the start angle. A 1 % change of the
    gradient (or of anything Omega1 follows at first order) fails it; the old 3 % did not see 2 %."""
    expected = PAPER_OMEGA1_TAU * (1 - 0.0015) * (1 + 0.0051)
    at0, atpi = paper_angles[0], paper_angles[-1]
    for row in (at0, atpi):
        assert row["omega1_tau"] > 0
        assert abs(row["omega1_tau"] / expected - 1) < 0.005, row["omega1_tau"]
    # it turns towards +y from either side: anticlockwise at theta = 0, clockwise at theta = pi
    assert at0["omega_tau"] > 0 and atpi["omega_tau"] < 0
    assert at0["beats"] == 12 and at0["speed"] > 0.1 and 0.1 < at0["amplitude"] < 0.25


def test_omega_follows_cos_theta(paper_angles):
    """Omega(theta) = Omega1 alpha cos(theta), theta the beat-averaged angle at mid-window.

    Omega1 is the least-squares amplitude of the cos law over the four angles (Omega0 = 0 for C0 = 0
    by the mirror x -> -x, so the fit goes through the origin); every angle must lie within 5 % of it
    (Omega / (alpha cos theta) is about 5 % higher at theta = pi/3 than at 0 in the paper's model too:
    the cos law is the leading harmonic)."""
    alpha = 0.4
    cos_mid = np.cos([row["theta_mid"] for row in paper_angles])
    omegas = np.array([row["omega_tau"] for row in paper_angles])
    omega1 = float(np.sum(omegas * cos_mid) / (alpha * np.sum(cos_mid**2)))
    assert omega1 == pytest.approx(PAPER_OMEGA1_TAU, rel=0.03)
    for theta0, row, c in zip(PAPER_ANGLES, paper_angles, cos_mid):
        assert abs(row["theta_mid"] - theta0) < 0.15
        want = omega1 * alpha * c
        # relative 5 %; near theta = pi/2 (cos -> 0) an absolute floor instead
        tol = 0.05 * omega1 * alpha * max(abs(c), 0.3)
        assert abs(row["omega_tau"] - want) < tol, (theta0, row["omega_tau"], want)
        if abs(c) > 0.3:
            assert np.sign(row["omega_tau"]) == np.sign(c)


def test_omega_linear_in_alpha(alpha_runs):
    """Omega / alpha is the same at alpha = 0.1, 0.2 and 0.4 within 1 %: Omega is odd in alpha
    (the mirror y -> -y), and its cubic term, under 3 % at alpha = 0.9 (tests/simulation), is
    (0.4 / 0.9)^2 of that at 0.4."""
    for k in (0, 1):                                   # theta0 = 0 and theta0 = pi
        per_alpha = np.array([alpha_runs[a][k]["omega1_tau"] for a in (0.1, 0.2, 0.4)])
        assert np.all(per_alpha > 0)
        spread = (per_alpha.max() - per_alpha.min()) / per_alpha.mean()
        assert spread < 0.01, per_alpha


# ------------------------------------------------- the asymmetric beat: predicted, then run
def _uniform_field_run(c0: float, beats: int = 8) -> dict:
    """Omega0 tau and speed of the beat with mean curvature C0 L = c0 in a uniform field: no
    gradient, so nothing here depends on the gradient's sign or size."""
    return measure(physics_scene({"field.kind": "uniform", "field.alpha": 0.0, "flagellum.c0": c0,
                                  "run.beats": beats, "run.transient": 2}))


def _spp_theta(omega0, w1a, theta0, t):
    """theta(t) of d theta/dt = Omega0 + Omega1 alpha cos theta (docs/model.md), scipy's RK45."""
    sol = solve_ivp(lambda _, y: [omega0 + w1a * math.cos(y[0])], (0.0, float(t[-1])), [theta0],
                    t_eval=t, rtol=1e-10, atol=1e-12)
    return sol.y[0]


@pytest.mark.slow
def test_c0_fixed_point():
    """C0 L = -0.0157, alpha = 0.4: a stable orientation at cos(theta*) = -Omega0 / (Omega1 alpha)
    with Omega1 alpha sin(theta*) > 0 (docs/model.md), Omega1 the published value, Omega0 measured
    without a gradient. Started below (theta0 = 0) and above (pi) it, the swimmer settles there and
    swims straight.

    Tolerance 0.05 rad: theta* moves by -cos(theta*) / sin(theta*) dOmega1 / Omega1 = 0.7 rad per
    unit relative error of Omega1, and Omega / (alpha cos theta) near theta* = 2.2 is ~5 % above its
    value at theta = 0 (test_omega_follows_cos_theta): 0.035 rad. A gradient of the wrong sign puts
    the stable point at -0.96 rad."""
    alpha, c0 = 0.4, -0.0157
    omega0 = _uniform_field_run(c0)["omega_tau"]
    assert omega0 > 0                                    # C0 < 0 turns anticlockwise
    w1a = PAPER_OMEGA1_TAU * alpha
    assert abs(omega0) < abs(w1a)                        # a fixed point exists
    theta_star = math.acos(-omega0 / w1a)                # in (0, pi): the stable one for w1a > 0
    # run until the SPP model is within 0.01 rad of theta* from either side, plus 20 %
    t = np.arange(3001.0)
    reach = max(t[np.argmax(np.abs(_spp_theta(omega0, w1a, th0, t) - theta_star) < 0.01)] for th0 in (0.0, math.pi))
    assert 0 < reach < 3000
    beats = int(1.2 * reach) + 20
    scene = physics_scene({"flagellum.c0": c0, "field.alpha": alpha, "run.beats": beats, "run.transient": 2})
    for row in measure_angles(scene, [0.0, math.pi], series=True):    # from below and from above theta*
        th_beats = np.asarray(row["theta_beats"])
        final = th_beats[-10:].mean()
        assert abs(wrap(final - theta_star)) < 0.05, (final, theta_star)
        slope = fits.rotation_rate(th_beats[-20:], 0)[0]
        assert abs(slope) < 5e-4                         # it has stopped turning: a straight path


@pytest.mark.slow
def test_c0_without_fixed_point_drifts_perpendicular():
    """C0 L = -0.0628, alpha = 0.4: |Omega0| > Omega1 alpha, so theta keeps rotating with the period
    Delta T = 2 pi / sqrt(Omega0^2 - (Omega1 alpha)^2) and the path drifts along x (perpendicular to
    the gradient) by the self-propelled-particle drift per cycle, with Omega1 the published value,
    Omega0 and v measured without a gradient:

        exact SPP:  Delta x = (2 pi v / (|Omega0| eps)) (1 - 1 / sqrt(1 - eps^2)),  eps = Omega1 alpha / Omega0
        paper:      P = -v Omega1 alpha pi / (Omega0 |Omega0| sqrt(1 - eps^2))     (its approximation)

    Tolerances: the period within 2 % (it depends on Omega1 only at order eps^2 = 0.19, and Omega1
    varies by ~5 % round the cycle), the drift within 5 % of the exact SPP value (the cos law's 5 %
    and the speed's variation with theta), the paper's approximation within 10 % (it is low by
    2 / (1 + sqrt(1 - eps^2)) - 1 = 5 % here). A gradient of the wrong sign reverses the drift."""
    alpha, c0 = 0.4, -0.0628
    ref = _uniform_field_run(c0)
    omega0, v = ref["omega_tau"], ref["speed"]
    w1a = PAPER_OMEGA1_TAU * alpha
    assert omega0 > abs(w1a)                             # no fixed point
    eps = w1a / omega0
    period = TWO_PI / math.sqrt(omega0**2 - w1a**2)
    drift = (TWO_PI * v / (abs(omega0) * eps)) * (1.0 - 1.0 / math.sqrt(1.0 - eps**2))
    paper = -v * w1a * math.pi / (omega0 * abs(omega0) * math.sqrt(1.0 - eps**2))
    assert drift < 0 and paper < 0
    transient = 2
    beats = int(1.3 * period) + 2 * transient
    scene = physics_scene({"flagellum.c0": c0, "field.alpha": alpha, "run.beats": beats,
                           "run.transient": transient})
    row = measure(scene, series=True)
    th = np.asarray(row["theta_beats"])
    com = np.asarray(row["com_beats"])
    assert np.all(np.diff(th[transient:]) > 0)           # keeps rotating anticlockwise
    # one full turn after the transient: beat-averaged theta at t = k + 1/2, beat-end com at t = k + 1
    t_theta = np.arange(th.size) + 0.5
    t_com = np.arange(th.size) + 1.0
    t_a = t_theta[transient]
    t_b = np.interp(th[transient] + TWO_PI, th, t_theta)
    assert t_b < t_theta[-1]
    assert t_b - t_a == pytest.approx(period, rel=0.02)
    dx, dy = (np.interp(t_b, t_com, com[:, d]) - np.interp(t_a, t_com, com[:, d]) for d in (0, 1))
    assert abs(dy) < 0.02 * abs(dx), (dx, dy)
    assert dx == pytest.approx(drift, rel=0.05)
    assert dx == pytest.approx(paper, rel=0.10)


@pytest.mark.filterwarnings("ignore::viscogym.simulation.errors.SubdividedStepWarning")   # the straight start curls
def test_four_wavelengths_swim_at_sine_generated_speed():
    """L = 4 lambda, tangent-angle amplitude theta0 = Ac / q = 0.3: within 3 % of the infinite-filament
    RFT speed U = (omega / q) J0(theta0) g S / (1 + g S), g = xi_perp / xi_par - 1,
    S = (1 - J0(2 theta0)) / 2 (docs/model.md), written out with scipy's J0."""
    wavelength, theta0 = 0.25, 0.3
    q = TWO_PI / wavelength
    scene = physics_scene({"flagellum.beads": 121, "flagellum.wavelength": wavelength,
                           "flagellum.amplitude": theta0 * q, "field.kind": "uniform", "field.alpha": 0.0,
                           "run.beats": 8, "run.transient": 2})
    row = measure(scene)
    g = 1.81 - 1.0
    s = 0.5 * (1.0 - j0(2 * theta0))
    want = (TWO_PI / q) * j0(theta0) * g * s / (1.0 + g * s)
    assert row["speed"] == pytest.approx(want, rel=0.03)
