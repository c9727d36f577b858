"""Physics of the bead-spring flagellum, each test against an independent reference.

References: the energy written out from CONVENTIONS.md in numpy (and its finite-difference gradient),
the exact discrete rotational drag of a rod, the RFT drag law, exact symmetries (mirror y -> -y,
alpha -> -alpha), the published Omega1 tau = 0.02196 of the paper, the analytic Omega(theta) law, the
fixed point of the SPP model and the sine-generated RFT speed. No test compares with numbers the code
under test printed before.

The long runs use :data:`PHYSICS_INTEGRATOR`; the N = 50 runs are shared between tests by
module-scoped fixtures and batch their start angles into one call of the kernel.
"""
from __future__ import annotations

import json
import math
import tomllib

import numpy as np
import pytest

from viscogym.analysis import fits as analysis
from viscogym.analysis import theory
from viscogym.cli import main
from viscogym.physics.friction import drag_forces
from viscogym.physics.forces import conservative_forces
from viscogym.analysis.measure import KEYS, measure, measure_angles
from viscogym.simulation.scene import Scene, SceneError, load_scene, scene_path, validate_scene
from viscogym.simulation.swimmers import Swimmers

# --------------------------------------------------------------------------------- configuration
PHYSICS_INTEGRATOR = "implicit"
"""Integrator of the physics runs. test_implicit.py shows it agrees with the paper's verlet
integrator (within 1 % at N = 30, the difference being verlet's bead mass)."""

PHYSICS_STEPS_PER_BEAT: int | float | None = None
"""Time steps per beat of the physics runs: an int; None for the integrator's own default; or, for
verlet only, a float f meaning f times the stability minimum ceil(1 / verlet_dt_bound) (about 3.2e5
per beat at N = 50; Omega1 is converged to 1e-6 relative already at 1.02x, the verlet default is 2x)."""

PAPER_OMEGA1_TAU = 0.02196          # the paper's Omega1 tau, N about 50
TWO_PI = 2.0 * math.pi


def physics_scene(overrides: dict | None = None, name: str = "paper-symmetric") -> Scene:
    """A shipped scene with ``overrides``, run by PHYSICS_INTEGRATOR at PHYSICS_STEPS_PER_BEAT."""
    over = {"integrator.kind": PHYSICS_INTEGRATOR, "integrator.steps_per_beat": None}
    over.update(overrides or {})
    scene = load_scene(name, over)
    spb = PHYSICS_STEPS_PER_BEAT
    if isinstance(spb, float):
        assert PHYSICS_INTEGRATOR == "verlet", "a float PHYSICS_STEPS_PER_BEAT is a verlet bound factor"
        spb = math.ceil(spb / Swimmers(scene).phys.verlet_dt_bound())
    return scene.with_overrides({"integrator.steps_per_beat": spb})


def small_scene(overrides: dict | None = None) -> Scene:
    """N = 20, 6 beats: cheap runs for the symmetry and determinism tests."""
    over = {"flagellum.beads": 20, "run.beats": 6, "run.transient": 2}
    over.update(overrides or {})
    return physics_scene(over)


def wrap(a):
    """Angle difference wrapped to (-pi, pi]."""
    return np.angle(np.exp(1j * np.asarray(a)))


# ------------------------------------------------------------------- energy and its gradient
def energy_reference(pos, t, c0, ac, omega, q, b, k, kappa):
    """U_bond + U_bend written out from CONVENTIONS.md (numpy, no code under test).

    U_bond = k/2 sum (|R_i| - b)^2; U_bend = kappa/(2 b^3) sum_i |R_{i+1} - Rot(b C(s_{i+1}, t)) R_i|^2,
    R_i = r_{i+1} - r_i, C(s, t) = C0 + Ac sin(-omega t + q s), s_j = j b.
    """
    r = np.diff(pos, axis=0)
    u_bond = 0.5 * k * np.sum((np.linalg.norm(r, axis=1) - b) ** 2)
    s = b * np.arange(1, pos.shape[0] - 1)
    ang = b * (c0 + ac * np.sin(-omega * t + q * s))
    c, sn = np.cos(ang), np.sin(ang)
    rot_r = np.stack([c * r[:-1, 0] - sn * r[:-1, 1], sn * r[:-1, 0] + c * r[:-1, 1]], axis=1)
    u_bend = 0.5 * kappa / b**3 * np.sum((r[1:] - rot_r) ** 2)
    return u_bond + u_bend


def random_bent_chain(rng, n, b, bend=0.6, stretch=0.05):
    """A chain with random bond angles (up to +-bend) and bond lengths b (1 +- stretch)."""
    angles = np.cumsum(rng.uniform(-bend, bend, n - 1)) + rng.uniform(0, TWO_PI)
    lengths = b * (1.0 + rng.uniform(-stretch, stretch, n - 1))
    steps = lengths[:, None] * np.stack([np.cos(angles), np.sin(angles)], axis=1)
    return np.vstack([np.zeros(2), np.cumsum(steps, axis=0)]) + rng.normal(size=2)


def paper_constants(n):
    """(b, omega, q, k, kappa) of the CONVENTIONS defaults for n beads: Sp^4 = 100, kappa/L = 3.18e-4 k b^2."""
    b = 1.0 / (n - 1)
    omega = TWO_PI
    kappa = omega / 100.0
    return b, omega, TWO_PI, kappa / (3.18e-4 * b * b), kappa


FORCE_CASES = {
    # name: (n, c0, ac, t, which terms): "both" uses the paper's k and kappa
    "paper-both": (50, -0.8, 6.28, 0.37, "both"),
    "paper-bend-only": (50, 1.3, 6.28, 0.81, "bend"),
    "paper-bond-only": (50, 0.5, 6.28, 0.12, "bond"),
    "large-angles": (8, 2.0, 20.0, 0.63, "both"),      # b C up to ~3 rad: the libm branch of the rotation
}


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("case", sorted(FORCE_CASES))
def test_forces_are_minus_energy_gradient(case, seed):
    n, c0, ac, t, terms = FORCE_CASES[case]
    b, omega, q, k, kappa = paper_constants(n)
    if terms == "bend":
        k = 0.0
    elif terms == "bond":
        kappa = 0.0
    rng = np.random.default_rng(seed)
    pos = random_bent_chain(rng, n, b)
    f = np.empty_like(pos)
    rot = np.empty((n - 2, 2))
    u = conservative_forces(pos, t, c0, ac, omega, q, b, k, kappa / b**3, rot, f)
    u_ref = energy_reference(pos, t, c0, ac, omega, q, b, k, kappa)
    assert u_ref > 0
    assert u == pytest.approx(u_ref, rel=1e-10)
    h = 1e-6 * b
    grad = np.empty_like(pos)
    for i in range(n):
        for d in range(2):
            p_plus, p_minus = pos.copy(), pos.copy()
            p_plus[i, d] += h
            p_minus[i, d] -= h
            grad[i, d] = (energy_reference(p_plus, t, c0, ac, omega, q, b, k, kappa)
                          - energy_reference(p_minus, t, c0, ac, omega, q, b, k, kappa)) / (2 * h)
    err = np.linalg.norm(f + grad) / np.linalg.norm(grad)
    assert err < 1e-6, f"|f + grad U| / |grad U| = {err:.3g}"


# ------------------------------------------------------------------------------------ drag
def _tangents(pos):
    """Unit tangents along r_{i+1} - r_{i-1}, one-sided at the ends (CONVENTIONS.md)."""
    n = pos.shape[0]
    lo = np.maximum(np.arange(n) - 1, 0)
    hi = np.minimum(np.arange(n) + 1, n - 1)
    t = pos[hi] - pos[lo]
    return t / np.linalg.norm(t, axis=1, keepdims=True)


def test_drag_parallel_and_perpendicular_coefficients():
    rng = np.random.default_rng(7)
    n = 9
    pos = random_bent_chain(rng, n, 0.125, bend=0.9)
    t = _tangents(pos)
    nrm = np.stack([-t[:, 1], t[:, 0]], axis=1)
    eta = rng.uniform(0.3, 3.0, n)
    xi_perp, xi_par = 0.125, 0.125 / 1.81
    f = np.empty_like(pos)
    speed = rng.uniform(-2, 2, (n, 1))
    drag_forces(pos, speed * t, eta, xi_perp, xi_par, f)          # along the tangent
    np.testing.assert_allclose(f, -(eta * xi_par)[:, None] * speed * t, rtol=1e-13, atol=1e-15)
    drag_forces(pos, speed * nrm, eta, xi_perp, xi_par, f)        # across it
    np.testing.assert_allclose(f, -(eta * xi_perp)[:, None] * speed * nrm, rtol=1e-13, atol=1e-15)
    a, c = rng.normal(size=(n, 1)), rng.normal(size=(n, 1))       # and any superposition
    drag_forces(pos, a * t + c * nrm, eta, xi_perp, xi_par, f)
    want = -eta[:, None] * (xi_par * a * t + xi_perp * c * nrm)
    np.testing.assert_allclose(f, want, rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("n", [3, 10, 50])
def test_rigid_rod_rotational_drag_is_exact(n):
    rng = np.random.default_rng(n)
    b = 1.0 / (n - 1)
    xi_perp, xi_par = b, b / 1.81                                 # per bead at eta0
    theta, centre, rate = rng.uniform(0, TWO_PI), rng.normal(size=2), rng.uniform(0.2, 3.0)
    offs = ((n - 1) / 2.0 - np.arange(n)) * b
    pos = centre + offs[:, None] * np.array([math.cos(theta), math.sin(theta)])
    exact = xi_perp * b**2 * n * (n**2 - 1) / 12.0
    assert theory.rod_rotational_drag(xi_perp, b, n) == pytest.approx(exact, rel=1e-14)
    # the torque of the drag on a rigid rotation about the centre
    rel = pos - centre
    vel = rate * np.stack([-rel[:, 1], rel[:, 0]], axis=1)
    f = np.empty_like(pos)
    drag_forces(pos, vel, np.ones(n), xi_perp, xi_par, f)
    torque = np.sum(rel[:, 0] * f[:, 1] - rel[:, 1] * f[:, 0])
    assert torque == pytest.approx(-exact * rate, rel=1e-12)
    assert analysis.rotational_friction(pos, np.ones(n), xi_perp, xi_par, rate) == pytest.approx(exact, rel=1e-12)
    assert analysis.rotational_friction(pos, np.full(n, 2.5), xi_perp, xi_par) == pytest.approx(2.5 * exact, rel=1e-12)


# ------------------------------------------------------------------------------ symmetries
def test_symmetric_beat_without_gradient_does_not_rotate():
    scene = small_scene({"field.kind": "uniform", "field.alpha": 0.0, "flagellum.c0": 0.0})
    for row in measure_angles(scene, [0.0, 1.0, 2.5, -2.0]):
        assert abs(row["omega_tau"]) < 1e-6
        assert row["omega1_tau"] is None
        assert row["speed"] > 0.05


def _run_series(scene: Scene, theta: float, t0: float = 0.0):
    """Beat-averaged theta and beat-end centre of mass of one swimmer started at time t0 (in tau)."""
    sw = Swimmers(scene, 1)
    sw.reset(np.array([theta]), np.zeros((1, 2)))
    sw.t[:] = t0
    s = sw.advance(scene.run.beats, scene.run.samples_per_beat)
    return analysis.beat_average(s.theta, s.samples_per_beat)[0], analysis.beat_end_values(s.com, s.samples_per_beat)[0]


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
    assert plus["omega_tau"] < -1e-3          # C0 > 0 turns clockwise (CONVENTIONS: C0 < 0 anticlockwise)
    assert minus["omega_tau"] == pytest.approx(-plus["omega_tau"], rel=1e-4)
    th_p, com_p = _run_series(scene_p, 0.7)
    th_m, com_m = _run_series(scene_m, -0.7, t0=0.5)
    np.testing.assert_allclose(th_m, -th_p, rtol=0, atol=1e-9)
    np.testing.assert_allclose(com_m * [1, -1], com_p, rtol=0, atol=1e-9)
    w_p, w_m = analysis.rotation_rate(th_p, 2)[0], analysis.rotation_rate(th_m, 2)[0]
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
    w_p = analysis.rotation_rate(th_p, 2)[0]
    w_m = analysis.rotation_rate(th_m, 2)[0]
    assert w_m == pytest.approx(-w_p, rel=1e-9)


def test_same_scene_twice_is_bit_identical():
    scene = small_scene({"run.beats": 3})
    runs = []
    for _ in range(2):
        sw = Swimmers(scene, 3)
        sw.reset(np.array([0.0, 1.0, -2.0]), np.array([[0.0, 0.0], [1.0, -1.0], [5.0, 3.0]]))
        s = sw.advance(3, 16)
        runs.append((s.t, s.theta, s.com, sw.pos.copy(), sw.vel.copy()))
    for a, b in zip(*runs):
        assert np.array_equal(a, b)


# --------------------------------------------------------------- paper parameters, N = 50
PAPER_ANGLES = (0.0, math.pi / 3, 2 * math.pi / 3, math.pi)


@pytest.fixture(scope="module")
def paper_angles():
    """Omega at the four start angles, alpha = 0.4, N = 50, C0 = 0: one batch."""
    scene = physics_scene({"run.beats": 12, "run.transient": 2})
    assert scene.flagellum.beads == 50 and scene.field.alpha == 0.4 and scene.flagellum.c0 == 0.0
    return measure_angles(scene, PAPER_ANGLES, series=True)


@pytest.fixture(scope="module")
def paper_omega1(paper_angles):
    """Omega1 tau measured at this N: mean over theta0 = 0 and pi (C0 = 0)."""
    return 0.5 * (paper_angles[0]["omega1_tau"] + paper_angles[-1]["omega1_tau"])


@pytest.fixture(scope="module")
def alpha_runs(paper_angles):
    """Omega at theta0 in {0, pi} for alpha in {0.1, 0.2, 0.4} (0.4 from paper_angles)."""
    runs = {0.4: [paper_angles[0], paper_angles[-1]]}
    for alpha in (0.1, 0.2):
        scene = physics_scene({"field.alpha": alpha, "run.beats": 12, "run.transient": 2})
        runs[alpha] = measure_angles(scene, [0.0, math.pi], series=True)
    return runs


def test_paper_omega1_and_positive_viscotaxis(paper_angles):
    at0, atpi = paper_angles[0], paper_angles[-1]
    for row in (at0, atpi):
        assert row["omega1_tau"] > 0
        assert row["omega1_tau"] == pytest.approx(PAPER_OMEGA1_TAU, rel=0.03)
    # it turns towards +y from either side: anticlockwise at theta = 0, clockwise at theta = pi
    assert at0["omega_tau"] > 0 and atpi["omega_tau"] < 0
    assert at0["beats"] == 12 and at0["speed"] > 0.1 and 0.1 < at0["amplitude"] < 0.25


def test_omega_follows_cos_theta(paper_angles):
    """Omega(theta) = Omega1 alpha cos(theta), theta the beat-averaged angle at mid-window.

    Omega1 is the least-squares amplitude of the cos law over the four angles (Omega0 = 0 for C0 = 0
    by the mirror x -> -x, so the fit goes through the origin); every angle must lie within 5 % of it.
    """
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
    for k in (0, 1):                                   # theta0 = 0 and theta0 = pi
        per_alpha = np.array([alpha_runs[a][k]["omega1_tau"] for a in (0.1, 0.2, 0.4)])
        assert np.all(per_alpha > 0)
        spread = (per_alpha.max() - per_alpha.min()) / per_alpha.mean()
        assert spread < 0.05, per_alpha


# ------------------------------------------------------------------------------ bad scenes
def _error(**sections) -> str:
    with pytest.raises(SceneError) as err:
        validate_scene(sections)
    return str(err.value)


def test_bad_scenes_name_key_and_range(tmp_path):
    msg = _error(flagellum={"beads": 2})
    assert "flagellum.beads" in msg and "2" in msg and ">= 3" in msg
    msg = _error(flagellum={"sp4": -5.0})
    assert "flagellum.sp4" in msg and "-5.0" in msg and "> 0" in msg
    msg = _error(flagellum={"stiffness": -1e-4})
    assert "flagellum.stiffness" in msg and "> 0" in msg
    msg = _error(flagellum={"bead": 50})
    assert "unknown key" in msg and "flagellum.bead" in msg
    msg = _error(colour={"red": 1})
    assert "unknown key" in msg and "colour" in msg
    for floor in (0.0, -0.2):
        msg = _error(field={"kind": "linear", "alpha": 0.5, "floor": floor})
        assert "field.floor" in msg and "> 0" in msg
    msg = _error(field={"kind": "comoving", "alpha": 2.5})
    assert "field.alpha" in msg
    # through a scene file and through --set style overrides
    bad = tmp_path / "bad.toml"
    bad.write_text("[flagellum]\nbeads = 1\n")
    with pytest.raises(SceneError, match="flagellum.beads"):
        load_scene(bad)
    with pytest.raises(SceneError, match="flagellum.sp4"):
        load_scene("paper-symmetric", ["flagellum.sp4=-1"])
    with pytest.raises(SceneError):
        load_scene("no-such-scene")


def test_verlet_step_above_stability_bound_is_refused():
    scene = load_scene("paper-symmetric", {"integrator.kind": "verlet", "flagellum.beads": 30})
    # the bound from CONVENTIONS.md: dt <= 1 / omega_max, omega_max^2 = (4 k + 16 kappa / b^3) / m
    n = 30
    b, _, _, k, kappa = paper_constants(n)
    m = 1e-3 * b                                        # m / (xi_perp b) = 1e-3 tau, xi_perp = 1 per L
    minimum = math.ceil(1.0 / math.sqrt(m / (4 * k + 16 * kappa / b**3)))
    with pytest.raises(SceneError) as err:
        Swimmers(scene.with_overrides({"integrator.steps_per_beat": minimum - 1}))
    msg = str(err.value)
    assert "integrator.steps_per_beat" in msg and "stability bound" in msg and f">= {minimum}" in msg
    Swimmers(scene.with_overrides({"integrator.steps_per_beat": minimum}))   # at the bound: accepted


# ------------------------------------------------------------------------------------- CLI
def test_cli_measure_json(capsys):
    code = main(["measure", "paper-symmetric", "--set", "run.beats=4", "--set", "flagellum.beads=20", "--json"])
    assert code == 0
    out = capsys.readouterr().out.strip().splitlines()
    assert len(out) == 1
    data = json.loads(out[0])
    assert set(data) == set(KEYS) == {"omega_tau", "omega1_tau", "speed", "amplitude", "beats", "wall_s"}
    assert data["beats"] == 4 and data["omega1_tau"] > 0 and data["wall_s"] > 0


def test_cli_errors_exit_2(capsys):
    assert main(["measure", "paper-symmetric", "--set", "flagellum.beads=2"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "flagellum.beads" in err[0]
    assert main(["measure", "paper-symmetric", "--set", "integrator.steps_per_beat=10"]) == 2
    assert "stability bound" in capsys.readouterr().err
    assert main(["scenes"]) == 0
    assert "paper-symmetric" in capsys.readouterr().out


def test_shipped_scene_is_the_paper():
    with open(scene_path("paper-symmetric"), "rb") as fh:
        raw = tomllib.load(fh)
    s = validate_scene(raw)
    f = s.flagellum
    assert (f.beads, f.amplitude, f.wavelength, f.c0, f.sp4, f.friction_ratio) == (50, 6.28, 1.0, 0.0, 100.0, 1.81)
    assert (s.field.kind, s.field.alpha) == ("comoving", 0.4)
    assert s.field.direction == pytest.approx(math.pi / 2)


# ---------------------------------------------------------------- long runs (fast integrator)
def _omega0(c0: float, beats: int = 8) -> float:
    """Omega0 tau: rotation rate of the beat with mean curvature C0 L = c0 in a uniform field."""
    scene = physics_scene({"field.kind": "uniform", "field.alpha": 0.0, "flagellum.c0": c0,
                           "run.beats": beats, "run.transient": 2})
    return measure(scene)["omega_tau"]


def test_c0_fixed_point(paper_omega1):
    """C0 L = -0.0157, alpha = 0.4: a stable orientation at cos(theta*) = -Omega0 / (Omega1 alpha)."""
    alpha, c0 = 0.4, -0.0157
    omega0 = _omega0(c0)
    assert omega0 > 0                                    # C0 < 0 turns anticlockwise
    fp = theory.fixed_points(omega0, paper_omega1, alpha)
    assert fp.exists
    # run until the SPP model is within 0.01 rad of theta*, plus 20 %
    t, _, _, th = theory.spp_trajectory(omega0, paper_omega1, alpha, 0.0, 0.0, 20_000.0, 1.0)
    near = np.abs(th - fp.stable) < 0.01
    assert near.any()
    beats = int(1.2 * t[np.argmax(near)]) + 20
    scene = physics_scene({"flagellum.c0": c0, "field.alpha": alpha, "run.beats": beats, "run.transient": 2})
    for row in measure_angles(scene, [0.0, math.pi], series=True):    # from below and from above theta*
        th_beats = np.asarray(row["theta_beats"])
        final = th_beats[-10:].mean()
        assert abs(wrap(final - fp.stable)) < 0.05, (final, fp.stable)
        slope = analysis.rotation_rate(th_beats[-20:], 0)[0]
        assert abs(slope) < 5e-4                         # it has stopped turning: a straight path


def test_c0_without_fixed_point_drifts_perpendicular(paper_omega1):
    """C0 L = -0.0628, alpha = 0.4: |Omega0| > Omega1 alpha, theta keeps rotating, drift along x."""
    alpha, c0 = 0.4, -0.0628
    omega0 = _omega0(c0)
    assert not theory.fixed_points(omega0, paper_omega1, alpha).exists
    period = theory.cycle_period(omega0, paper_omega1, alpha)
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
    dx, dy = (np.interp(t_b, t_com, com[:, d]) - np.interp(t_a, t_com, com[:, d]) for d in (0, 1))
    assert abs(dy) < 0.1 * abs(dx), (dx, dy)
    # sign and size of the drift per cycle of the SPP model (its exact drift along x)
    spp = theory.pitch_exact(row["speed"], omega0, paper_omega1, alpha)
    assert np.sign(dx) == np.sign(spp)
    assert dx == pytest.approx(spp, rel=0.3)


def test_four_wavelengths_swim_at_sine_generated_speed():
    """L = 4 lambda, tangent-angle amplitude theta0 = Ac / q = 0.3: within 3 % of the infinite-filament RFT speed."""
    wavelength, theta0 = 0.25, 0.3
    q = TWO_PI / wavelength
    scene = physics_scene({"flagellum.beads": 121, "flagellum.wavelength": wavelength,
                           "flagellum.amplitude": theta0 * q, "field.kind": "uniform", "field.alpha": 0.0,
                           "run.beats": 8, "run.transient": 2})
    row = measure(scene)
    want = theory.sine_generated_speed(theta0, TWO_PI, q, scene.flagellum.friction_ratio)
    assert row["speed"] == pytest.approx(want, rel=0.03)
