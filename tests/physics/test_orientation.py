"""The orientation model's kernel against exact solutions, its table against what it interpolates,
its noise against the diffusion law, and its tables' validation."""
import json
import math

import numpy as np
import pytest

from viscogym.physics.orientation import rates_at
from viscogym.physics.params import RATE_NAMES, Rates, pad_table
from viscogym.simulation import SceneError, load_scene
from viscogym.simulation.orientation import OrientationSwimmers
from viscogym.simulation.rates import save_rates

C0_NODES = np.linspace(-1.0, 1.0, 5)
SIGMA_NODES = np.linspace(0.0, 4.0, 5)


def table_file(tmp_path, scene, omega0=0.0, omega1=0.0, speed=0.1, drift=0.0, start_turn=0.0, name="rates.json"):
    """A table with the given rates (numbers, or functions of (c0, sigma) on the node mesh)."""
    c0, sigma = np.meshgrid(C0_NODES, SIGMA_NODES)
    values = {}
    for key, value in zip(RATE_NAMES, (omega0, omega1, speed, drift, start_turn)):
        values[key] = value(c0, sigma) if callable(value) else np.full(c0.shape, float(value))
    path = tmp_path / name
    save_rates(path, C0_NODES, SIGMA_NODES, values, scene, {"made by": "test"})
    return str(path)


def swimmers(tmp_path, field=None, noise=0.0, batch=1, **rates):
    scene = load_scene("viscotaxis", {"model.kind": "spp", "field.kind": "uniform", **(field or {}),
                                      "noise.rotational_diffusion": noise})
    scene = scene.with_overrides({"model.rates": table_file(tmp_path, scene, **rates)})
    return OrientationSwimmers(scene, batch)


def test_uniform_field_circle_is_exact(tmp_path):
    """Constant Omega0, v and drift phi: a circle of radius v / Omega0, the velocity at theta + phi."""
    w, v, phi = 0.3, 0.12, 0.2
    sw = swimmers(tmp_path, omega0=w, speed=v, drift=phi)
    th0, x0, y0 = 0.4, 1.0, -2.0
    sw.reset(np.array([th0]), np.array([[x0, y0]]))
    beats = 10
    s = sw.advance(beats)
    t = s.t[-1]
    assert sw.theta[0] == pytest.approx(th0 + w * t, abs=1e-12)
    a0, a1 = th0 + phi, th0 + phi + w * t
    x = x0 + v / w * (math.sin(a1) - math.sin(a0))
    y = y0 - v / w * (math.cos(a1) - math.cos(a0))
    # a midpoint step with a constant turn moves v dt cos(mid-angle) where the circle moves its chord
    # v dt sinc(w dt / 2) cos(mid-angle): a relative error (w dt)^2 / 24 per step (4 steps per beat)
    assert sw.steps_per_beat == 4
    err = np.hypot(sw.xy[0, 0] - x, sw.xy[0, 1] - y)
    assert err <= 1.05 * v * t * (w * sw.dt) ** 2 / 24


def test_uniform_gradient_turning_follows_the_gudermannian(tmp_path):
    """Omega0 = 0 in the exponential field (grad ln eta = alpha everywhere): d theta/dt = Omega1 alpha
    cos(theta), solved by gd^-1(theta) = Omega1 alpha t + const."""
    w1, alpha = 0.5, 0.4
    sw = swimmers(tmp_path, field={"field.kind": "exponential", "field.alpha": alpha, "model.steps_per_beat": 32},
                  omega1=w1)
    th0 = -1.0
    sw.reset(np.array([th0]), np.zeros((1, 2)))
    s = sw.advance(8)
    exact = math.atan(math.sinh(w1 * alpha * s.t[-1] + math.asinh(math.tan(th0))))
    assert sw.theta[0] == pytest.approx(exact, abs=1e-5)


def test_a_swimmer_stops_at_the_first_sample_beyond_the_viscosity_range(tmp_path):
    """Straight up an exponential field (ln eta = 2 x, v = 1 L/tau): ln eta passes LOG_ETA_RUN_LIMIT at
    x = 10, mid-call; the samples up to there are recorded, the ones of the step that crossed and
    after it are not, and the swimmer keeps the state at the end of that step."""
    from viscogym.physics.params import LOG_ETA_RUN_LIMIT
    from viscogym.physics.sampling import VISCOSITY_RANGE

    alpha = 2.0
    sw = swimmers(tmp_path, field={"field.kind": "exponential", "field.alpha": alpha, "field.direction": 0.0},
                  speed=1.0)
    sw.reset(np.array([0.0]), np.zeros((1, 2)))
    s = sw.advance(20, raise_on_divergence=False)
    assert sw.status[0] == VISCOSITY_RANGE
    recorded = np.isfinite(s.com[0, :, 0])
    k = int(recorded.sum())
    assert 0 < k < recorded.size and recorded[:k].all()              # a prefix of the call's samples
    assert alpha * s.com[0, k - 1, 0] <= LOG_ETA_RUN_LIMIT < alpha * sw.xy[0, 0]
    assert sw.xy[0, 0] - s.com[0, k - 1, 0] == pytest.approx(sw.dt, rel=1e-9)   # the step that crossed


def test_a_swimmer_stops_at_the_first_sample_beyond_the_position_range(tmp_path):
    """Straight along +x at v = 100 L/tau (the largest rate a table may hold) from 200 L inside the
    position range: it stops with POSITION_RANGE at the step that crossed x = POSITION_RUN_LIMIT, the
    samples before it recorded, as the chain stops (same check, sampling.run_range_status)."""
    from viscogym.physics.params import POSITION_RUN_LIMIT
    from viscogym.physics.sampling import POSITION_RANGE

    sw = swimmers(tmp_path, speed=100.0)
    sw.reset(np.array([0.0]), np.array([[POSITION_RUN_LIMIT - 200.0, 0.0]]))
    s = sw.advance(20, raise_on_divergence=False)
    assert sw.status[0] == POSITION_RANGE
    recorded = np.isfinite(s.com[0, :, 0])
    k = int(recorded.sum())
    assert 0 < k < recorded.size and recorded[:k].all()
    assert s.com[0, k - 1, 0] <= POSITION_RUN_LIMIT < sw.xy[0, 0]


@pytest.mark.parametrize("theta", [0.0, 0.7, 1.5707963, 2.5, -1.2])
def test_body_gradient_in_the_comoving_field_is_the_calibrations(theta):
    """The kernel's body-averaged gradient and the formula the calibration divides by agree."""
    from viscogym.physics.params import COMOVING, field_params
    from viscogym.physics.orientation import body_gradient, comoving_body_gradient

    alpha = 0.3
    fp = field_params(1, alpha, math.pi / 2, 0.05)[0]
    _, gx, gy = body_gradient(COMOVING, fp, np.zeros((4, 4)), 0.0, 2.0, -1.0, math.cos(theta), math.sin(theta))
    assert gx == pytest.approx(0.0, abs=1e-15)
    assert gy == pytest.approx(comoving_body_gradient(alpha, math.sin(theta)), rel=1e-14)


def test_rates_follow_the_local_sperm_number(tmp_path):
    """In the linear field the speed is the table's at log10(Sp^4 eta / eta0): where eta = 10 eta0
    the swimmer moves at the speed of the node one decade up (a table linear in sigma)."""
    sw = swimmers(tmp_path, field={"field.kind": "linear", "field.alpha": 0.9, "field.direction": 0.0},
                  speed=lambda c0, sigma: 0.05 * sigma)
    sw.reset(np.array([math.pi / 2]), np.array([[10.0, 0.0]]))     # eta = 1 + 0.9 x 10 = 10, moving along +y
    y0 = sw.xy[0, 1]
    sw.advance(1)
    assert (sw.xy[0, 1] - y0) == pytest.approx(0.05 * (math.log10(100.0) + 1.0), rel=1e-9)


def test_table_interpolation_is_exact_for_a_bilinear_function_and_clamped_outside():
    values = np.zeros((5, len(SIGMA_NODES), len(C0_NODES)))
    c0, sigma = np.meshgrid(C0_NODES, SIGMA_NODES)
    values[0] = 0.1 + 0.3 * c0 - 0.05 * sigma + 0.02 * c0 * sigma
    rates = Rates(pad_table(values), -1.0, 0.5, 0.0, 1.0, 2.0)
    rng = np.random.default_rng(1)
    for c, s in [*rng.uniform([-1, 0], [1, 4], size=(50, 2)), (-1.0, 0.0), (1.0, 4.0), (0.9, 3.9)]:
        assert rates_at(rates, c, s)[0] == pytest.approx(0.1 + 0.3 * c - 0.05 * s + 0.02 * c * s, abs=1e-12)
    assert rates_at(rates, 3.0, 9.0)[0] == pytest.approx(rates_at(rates, 1.0, 4.0)[0], abs=1e-15)


def test_the_kernels_table_line_is_the_full_interpolation_to_the_bit():
    """The kernel interpolates in C0 once per call (collapse_c0) and then in sigma (line_rates): the
    same sums in the same order as rates_at, so the same numbers to the bit, also beyond the edges."""
    from viscogym.physics.orientation import collapse_c0, line_rates

    rng = np.random.default_rng(2)
    values = rng.normal(size=(5, len(SIGMA_NODES), len(C0_NODES)))
    rates = Rates(pad_table(values), -1.0, 0.5, 0.0, 1.0, 2.0)
    line = np.empty((4, rates.values.shape[1]))
    for c, s in [*rng.uniform([-1.5, -1.0], [1.5, 5.0], size=(200, 2)), (-1.0, 0.0), (1.0, 4.0)]:
        collapse_c0(rates, c, line)
        assert line_rates(rates, line, s) == rates_at(rates, c, s)


def test_rotational_noise_diffuses_the_angle(tmp_path):
    """No turning: Var(theta(t) - theta(0)) = 2 D_r t (4000 swimmers: standard error 2.2 %)."""
    d_r, beats = 0.05, 10
    sw = swimmers(tmp_path, noise=d_r, batch=4000)
    sw.reset(np.zeros(4000), np.zeros((4000, 2)))
    sw.advance(beats)
    assert np.var(sw.theta) == pytest.approx(2.0 * d_r * beats, rel=0.08)


def test_same_seed_same_path_bit_for_bit(tmp_path):
    runs = []
    for _ in range(2):
        sw = swimmers(tmp_path, noise=0.1, batch=3, omega0=0.1)
        sw.reset(np.zeros(3), np.zeros((3, 2)), seeds=[5, 6, 7])
        runs.append(sw.advance(5).com.copy())
    assert np.array_equal(runs[0], runs[1])


def test_a_table_of_another_flagellum_is_refused(tmp_path):
    other = load_scene("viscotaxis", {"flagellum.beads": 40})
    path = table_file(tmp_path, other)
    scene = load_scene("viscotaxis", {"model.kind": "spp", "model.rates": path})
    with pytest.raises(SceneError, match="model.rates .* measured for the flagellum"):
        OrientationSwimmers(scene)


@pytest.mark.parametrize("change, message", [
    (lambda d: d.update(format="other"), "not a viscogym-rates table"),
    (lambda d: d.update(speed=[[1.0]]), "malformed table: speed"),
    (lambda d: d["omega0"][0].__setitem__(0, None), "malformed table"),
    (lambda d: d["c0"].update(step=0.0), "malformed table: c0.step = 0.0: Input should be greater than 0"),
])
def test_a_malformed_table_gets_one_line(tmp_path, change, message):
    scene = load_scene("viscotaxis")
    path = table_file(tmp_path, scene)
    data = json.loads(open(path).read())
    change(data)
    with open(path, "w") as f:
        json.dump(data, f)
    with pytest.raises(SceneError, match=message) as err:
        OrientationSwimmers(scene.with_overrides({"model.kind": "spp", "model.rates": path}))
    assert "\n" not in str(err.value)


def test_no_table_for_this_flagellum_says_how_to_make_one():
    scene = load_scene("viscotaxis", {"model.kind": "spp", "flagellum.beads": 23})
    with pytest.raises(SceneError, match="viscogym calibrate"):
        OrientationSwimmers(scene)


def test_the_start_turn_comes_once_after_each_reset(tmp_path):
    """A swimmer just reset turns by the table's start turn in its first beat, and only then."""
    sw = swimmers(tmp_path, start_turn=0.07, batch=2)
    sw.reset(np.array([0.5, -1.0]), np.zeros((2, 2)))
    sw.advance(1)
    assert sw.theta == pytest.approx([0.57, -0.93], abs=1e-15)
    sw.advance(2)
    assert sw.theta == pytest.approx([0.57, -0.93], abs=1e-15)
    sw.reset(np.array([0.0]), np.zeros((1, 2)), which=[1])
    sw.advance(1)
    assert sw.theta == pytest.approx([0.57, 0.07], abs=1e-15)


def test_fewer_steps_than_samples_are_sampled_along_each_step(tmp_path):
    """4 midpoint steps per beat and 32 samples: each step's 8 samples lie on its straight line,
    equally spaced, the eighth at its end, which is the state a run of whole steps reaches."""
    sw = swimmers(tmp_path, omega0=0.3, speed=0.12)
    assert (sw.steps_per_beat, sw.scene.run.samples_per_beat) == (4, 32)
    sw.reset(np.array([0.4]), np.array([[1.0, -2.0]]))
    s = sw.advance(2)
    ends = np.concatenate([[[1.0, -2.0]], s.com[0, 7::8]])                  # the step ends
    for k in range(8):
        f = (k + 1) / 8
        np.testing.assert_allclose(s.com[0, k::8], ends[:-1] + f * (ends[1:] - ends[:-1]), rtol=0, atol=1e-15)
    whole = swimmers(tmp_path, omega0=0.3, speed=0.12)
    whole.reset(np.array([0.4]), np.array([[1.0, -2.0]]))
    w = whole.advance(2, samples_per_beat=4)                                 # one sample per step
    np.testing.assert_array_equal(w.com[0], s.com[0, 7::8])
    np.testing.assert_array_equal(whole.xy, sw.xy)
