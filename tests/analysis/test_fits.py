"""The measurement reductions of viscogym.analysis.fits on synthetic data with known answers."""
from __future__ import annotations

import math

import numpy as np
import pytest

from tests.physics.reference import FRICTION_RATIO, make_chain, random_bent_chain, rft_tensors
from viscogym.analysis import fits


def test_beat_average_drops_a_partial_beat():
    values = np.arange(2 * 11, dtype=float).reshape(2, 11)        # 2 swimmers, 2 full beats of 4 + 3
    got = fits.beat_average(values, 4)
    np.testing.assert_array_equal(got, [[1.5, 5.5], [12.5, 16.5]])


def test_rotation_rate_of_a_linear_angle():
    """theta_beats = theta0 + Omega t at the beat centres t = k + 1/2: the slope after the transient is
    Omega exactly, and the value at mid-window is theta at the window's mean time."""
    omega = np.array([0.013, -0.4])
    tb = np.arange(12) + 0.5
    theta = 0.7 + omega[:, None] * tb[None, :] + np.array([[0.0], [1.0]])
    theta[:, :3] += np.array([[0.5], [-0.2]])                       # a transient that must be left out
    slope, mid = fits.rotation_rate(theta, 3)
    np.testing.assert_allclose(slope, omega, rtol=1e-12)
    np.testing.assert_allclose(mid, 0.7 + omega * tb[3:].mean() + np.array([0.0, 1.0]), rtol=1e-12)
    s, m = fits.linear_slope(np.array([2.0, 4.0, 6.0]), np.array([1.0, 2.0, 3.0]))
    assert (s, m) == (2.0, 4.0)


def test_swimming_speed_is_the_beat_to_beat_displacement():
    """A centre of mass that wiggles within each beat (same phase every beat) and advances by v per
    beat along a fixed direction: the speed is v, whatever the wiggle."""
    spb, beats, v = 8, 6, 0.145
    t = (np.arange(spb * beats) + 1) / spb
    d = np.array([math.cos(2.2), math.sin(2.2)])
    wiggle = 0.03 * np.sin(2 * math.pi * t)[:, None] * np.array([1.0, -0.5])
    com = (v * t)[:, None] * d + wiggle + np.array([3.0, -1.0])
    ends = fits.beat_end_values(com[None], spb)[0]
    np.testing.assert_allclose(ends, com[spb - 1::spb])
    assert fits.swimming_speed(com[None], spb, 2)[0] == pytest.approx(v, rel=1e-12)


@pytest.mark.parametrize("phi", [0.0, 1.1, -2.7])
def test_beat_amplitude_of_a_travelling_sine(phi):
    """Beads at x_i = i / N over one wavelength (16 beads), lateral A sin(q x - omega t) at 16 times
    of a beat: the centre of mass stays on the axis, and the phase q x_i - omega t_s hits pi/2, so
    half the peak-to-peak excursion is A exactly, in any orientation phi and position."""
    n, s, amp = 16, 16, 0.17
    x = np.arange(n) / n
    t = np.arange(s) / s
    lateral = amp * np.sin(2 * math.pi * (x[None, :] - t[:, None]))
    body = np.stack([np.broadcast_to(-x, lateral.shape), lateral], axis=-1)      # bead 0 ahead (+x)
    c, sn = math.cos(phi), math.sin(phi)
    rot = np.array([[c, -sn], [sn, c]])
    shapes = (body @ rot.T + np.array([5.0, -2.0]))[:, None]                     # (S, B = 1, N, 2)
    assert fits.beat_amplitude(shapes)[0] == pytest.approx(amp, rel=1e-12)


def test_rotational_friction_of_a_bent_chain():
    """xi_R = T / Omega for a rigid rotation about the centre of mass, T the torque of the RFT drag
    -Xi_i v_i (tensors written out in tests/physics/reference.py), in a non-uniform eta."""
    rng = np.random.default_rng(11)
    chain = make_chain(15)
    pos = random_bent_chain(rng, 15, chain.b, bend=0.5)
    eta = rng.uniform(0.5, 2.0, 15)
    rel = pos - pos.mean(axis=0)
    vel = 0.8 * np.stack([-rel[:, 1], rel[:, 0]], axis=1)
    f = -np.einsum("nij,nj->ni", rft_tensors(pos, eta, chain.b, chain.b / FRICTION_RATIO), vel)
    torque = np.sum(rel[:, 0] * f[:, 1] - rel[:, 1] * f[:, 0])
    assert fits.rotational_friction(chain, pos, eta, 0.8) == pytest.approx(-torque / 0.8, rel=1e-12)


# -- Omega1 from a run in which the swimmer turns --------------------------------------------------
def _gudermannian_series(rate: float, beats: int) -> np.ndarray:
    """Beat averages of theta(t) = 2 atan(tanh(rate t / 2)), the exact solution of
    d theta / dt = rate cos(theta), theta(0) = 0 (a passive swimmer turning towards the gradient)."""
    t = np.linspace(0.0, beats, beats * 64, endpoint=False) + 0.5 / 64
    return (2.0 * np.arctan(np.tanh(rate * t / 2.0))).reshape(beats, 64).mean(axis=1)[None, :]


def test_omega1_of_a_nearly_constant_rate_is_recovered_without_warning():
    import warnings

    from viscogym.analysis.measure import summarise_beats
    from viscogym.simulation.scene import load_scene

    scene = load_scene("paper-symmetric", {"run.beats": 12, "run.transient": 2})
    rate = 0.022 * scene.field.alpha                     # Omega1 alpha, 1 / tau
    theta = _gudermannian_series(rate, 12)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        row = summarise_beats(scene, theta, np.zeros((1, 12, 2)), None, 0.0)[0]
    assert row["omega1_tau"] == pytest.approx(0.022, rel=2e-3)


@pytest.mark.bad_input(
    'a measurement whose swimmer turned over the fit window (long runs: it aligns)',
    '`viscogym measure`',
    'a one-line `FitWarning`: Omega1 is not meaningful, with the change of the gradient cosine; fewer'
    ' `run.beats` or a smaller `field.alpha`',
    section='runs')
def test_omega1_after_the_swimmer_has_aligned_warns():
    from viscogym.analysis.measure import FitWarning, summarise_beats
    from viscogym.simulation.scene import load_scene

    scene = load_scene("paper-symmetric", {"run.beats": 1000, "run.transient": 2})
    theta = _gudermannian_series(0.022 * scene.field.alpha, 1000)    # cos(theta) falls to ~1e-4
    with pytest.warns(FitWarning, match="run.beats"):
        row = summarise_beats(scene, theta, np.zeros((1, 1000, 2)), None, 0.0)[0]
    assert abs(row["omega1_tau"] - 0.022) > 0.005          # what the warning is about: far off
