"""Rotational noise on whole swimmers, against the laws of rotational diffusion."""
from __future__ import annotations

import math

import numpy as np
import pytest

from viscogym.simulation import Swimmers, load_scene

D_R = 0.01          # 1 / tau


def _noisy(batch, **over):
    scene = load_scene("paper-symmetric", {"flagellum.beads": 10, "integrator.kind": "implicit",
                                           "field.kind": "uniform", "run.samples_per_beat": 4,
                                           "noise.rotational_diffusion": D_R, **over})
    sw = Swimmers(scene, batch=batch)
    sw.reset(np.zeros(batch), np.zeros((batch, 2)))
    return sw


@pytest.mark.slow
def test_polarity_diffuses_with_variance_2_dr_t():
    """Uniform viscosity, C0 = 0: the beat turns the swimmer by nothing net, and the dynamics is
    rotation-invariant, so the angle's increments over whole beats are the sum of the kicks:
    independent (lag-1 correlation 0) with variance 2 D_r tau. 400 swimmers x 30 beats: the
    sample variance's relative standard error is sqrt(2 / 12000) = 1.3 %; allowed 5 %."""
    sw = _noisy(400)
    sw.advance(1)
    theta = sw.advance(30).theta[:, 3::4]                 # at the beat ends (the same phase)
    inc = np.diff(theta, axis=1)
    assert inc.var() == pytest.approx(2 * D_R * 1.0, rel=0.05)
    assert abs(inc.mean()) < 4 * math.sqrt(2 * D_R / inc.size)
    lag1 = np.corrcoef(inc[:, :-1].ravel(), inc[:, 1:].ravel())[0, 1]
    assert abs(lag1) < 4 / math.sqrt(inc.size)


def test_noise_is_reproducible_and_independent_of_batch_and_call_split():
    """Swimmer i's stream depends on (noise.seed, i) only: the same angles in a batch of 3 and of 5,
    in one call of 4 beats and in four calls of one, bit for bit; another seed changes them."""
    a = _noisy(3)
    one = a.advance(4).theta
    b = _noisy(5)
    split = np.concatenate([b.advance(1).theta for _ in range(4)], axis=1)
    np.testing.assert_array_equal(one, split[:3])
    c = _noisy(3, **{"noise.seed": 1})
    assert not np.array_equal(c.advance(4).theta, one)
    np.testing.assert_array_equal(_noisy(3).advance(4).theta, one)


def test_reset_seeds_choose_the_streams():
    a, b = _noisy(2), _noisy(2)
    a.reset(np.zeros(2), np.zeros((2, 2)), seeds=[7, 8])
    b.reset(np.zeros(2), np.zeros((2, 2)), seeds=[8, 7])
    ta, tb = a.advance(2).theta, b.advance(2).theta
    np.testing.assert_array_equal(ta[0], tb[1])
    np.testing.assert_array_equal(ta[1], tb[0])


@pytest.mark.slow
def test_measure_reports_the_rotational_diffusion_it_was_given():
    """The estimator of analysis.measure.rotational_diffusion (increments of beat averages) against
    the set D_r: 100 swimmers x 38 increments, relative standard error sqrt(2 / 36) / 10 = 2.4 %;
    allowed 4 of them. Noise-free scenes do not report it."""
    from viscogym.analysis.measure import measure_angles

    scene = load_scene("paper-symmetric", {"flagellum.beads": 10, "integrator.kind": "implicit",
                                           "field.kind": "uniform", "noise.rotational_diffusion": D_R,
                                           "run.beats": 40, "run.transient": 0})
    rows = measure_angles(scene, np.linspace(-math.pi, math.pi, 100, endpoint=False))
    d = np.array([r["rotational_diffusion"] for r in rows])
    assert d.mean() == pytest.approx(D_R, rel=4 * math.sqrt(2 / 36) / 10)
    quiet = measure_angles(load_scene("paper-symmetric", {"flagellum.beads": 10, "run.beats": 4}), [0.0])[0]
    assert "rotational_diffusion" not in quiet


@pytest.mark.slow
def test_stationary_headings_in_the_comoving_gradient_follow_exp_pe_sin_theta():
    """Fokker-Planck: d theta = Omega1 alpha cos(theta) dt + sqrt(2 D_r) dW has the stationary density
    p(theta) ~ exp(Pe sin theta), Pe = Omega1 alpha / D_r, so <sin theta> = I1(Pe) / I0(Pe) = 0.698
    at Pe = 2 (gradient along +y: sin theta is the heading's share up the gradient). Omega1 is
    measured first at the same N and steps without noise (the cos-harmonic of Omega(theta) over 12
    angles; the next harmonic is 4 % of it at alpha = 0.8). 1000 swimmers start from p, 100 beats;
    the standard error is that of the 1000 independent per-swimmer means (about 0.01, 1.4 %);
    allowed 4 of them."""
    from scipy.special import iv

    from viscogym.analysis.measure import measure_angles

    alpha, batch, beats = 0.8, 1000, 100
    base = {"flagellum.beads": 10, "integrator.kind": "implicit", "field.alpha": alpha,
            "run.samples_per_beat": 4}
    rows = measure_angles(load_scene("paper-symmetric", {**base, "run.beats": 6}),
                          np.linspace(-math.pi, math.pi, 12, endpoint=False), series=True)
    mid = np.array([r["theta_mid"] for r in rows])
    harmonics = np.stack([np.cos(mid), np.sin(mid), np.ones_like(mid), np.cos(2 * mid), np.sin(2 * mid)], 1)
    omega1 = np.linalg.lstsq(harmonics, np.array([r["omega_tau"] for r in rows]), rcond=None)[0][0] / alpha
    d_r = omega1 * alpha / 2.0                                        # Pe = 2

    rng = np.random.default_rng(0)                                    # rejection sampling of p
    starts = []
    while len(starts) < batch:
        x = rng.uniform(-math.pi, math.pi)
        if rng.uniform() < math.exp(2.0 * (math.sin(x) - 1.0)):
            starts.append(x)
    sw = Swimmers(load_scene("paper-symmetric", {**base, "noise.rotational_diffusion": d_r}), batch=batch)
    sw.reset(np.array(starts), np.zeros((batch, 2)))
    per_swimmer = np.sin(sw.advance(beats, warn_substeps=False).theta).mean(axis=1)
    se = per_swimmer.std(ddof=1) / math.sqrt(batch)
    assert se < 0.015
    assert abs(per_swimmer.mean() - iv(1, 2.0) / iv(0, 2.0)) < 4 * se
