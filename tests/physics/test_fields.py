"""Viscosity fields against the formulas of docs/model.md written out by hand, for every kind and
gradient directions all round the circle: d = (cos phi, sin phi), positions in L,

    uniform      1
    comoving     1 + alpha (r - r_cm) . d
    linear       max(floor, 1 + alpha r . d)
    exponential  exp(alpha r . d)         (ln eta = alpha r . d exactly, without overflow)
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from viscogym.physics.fields import (CLIP_ETA, bead_viscosity, fill_viscosity, log_viscosity_at, log_viscosity_grid,
                                     log_viscosity_points)
from viscogym.physics.params import COMOVING, EXPONENTIAL, FIELD_KINDS, GRID, LINEAR, NO_GRIDS, UNIFORM, Field, field_params

NO_GRID = NO_GRIDS[0]

DIRECTIONS = (math.pi / 2, 0.0, 3 * math.pi / 4, -2.3, 5.5)
KINDS = ("uniform", "comoving", "linear", "exponential")


def eta_by_hand(kind, alpha, phi, floor, x, y, xcm=0.0, ycm=0.0):
    """eta / eta0 of docs/model.md."""
    s = x * math.cos(phi) + y * math.sin(phi)
    if kind == "uniform":
        return np.ones_like(s)
    if kind == "comoving":
        return 1.0 + alpha * (s - (xcm * math.cos(phi) + ycm * math.sin(phi)))
    if kind == "linear":
        return np.maximum(floor, 1.0 + alpha * s)
    return np.exp(alpha * s)


def log_eta_by_hand(kind, alpha, phi, floor, x, y):
    """ln(eta / eta0) at an absolute point (0 in the comoving field: its value at the swimmer's centre)."""
    if kind in ("uniform", "comoving"):
        return np.zeros_like(np.asarray(x, dtype=float))
    if kind == "exponential":
        return alpha * (x * math.cos(phi) + y * math.sin(phi))
    return np.log(eta_by_hand(kind, alpha, phi, floor, x, y))


def _points(seed=0, m=40):
    rng = np.random.default_rng(seed)
    return rng.uniform(-3.0, 3.0, (m, 2))


def test_kind_codes_and_records():
    assert (FIELD_KINDS["uniform"], FIELD_KINDS["comoving"], FIELD_KINDS["linear"], FIELD_KINDS["exponential"],
            FIELD_KINDS["grid"]) == (UNIFORM, COMOVING, LINEAR, EXPONENTIAL, GRID)
    assert len(set(FIELD_KINDS.values())) == 5
    for phi in DIRECTIONS:
        rec = field_params(3, -0.7, phi, 0.2)
        assert rec.shape == (3,)
        np.testing.assert_array_equal(rec["alpha"], -0.7)
        np.testing.assert_array_equal(rec["floor"], 0.2)
        np.testing.assert_allclose(rec["dx"], math.cos(phi), rtol=0, atol=1e-15)
        np.testing.assert_allclose(rec["dy"], math.sin(phi), rtol=0, atol=1e-15)


@pytest.mark.parametrize("phi", DIRECTIONS)
@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("alpha", [0.4, -1.3])
def test_bead_viscosity_matches_the_formula(kind, alpha, phi):
    floor = 0.3                                   # alpha |r| up to ~5 here: the linear floor is hit
    fp = field_params(1, alpha, phi, floor)[0]
    xcm, ycm = 0.7, -1.1
    pts = _points()
    got = np.array([bead_viscosity(FIELD_KINDS[kind], fp, NO_GRID, 0.0, x, y, xcm, ycm) for x, y in pts])
    want = eta_by_hand(kind, alpha, phi, floor, pts[:, 0], pts[:, 1], xcm, ycm)
    np.testing.assert_allclose(got, want, rtol=1e-14, atol=1e-15)
    if kind == "linear":
        assert np.any(got == floor) and np.any(got > floor)


@pytest.mark.parametrize("phi", DIRECTIONS)
@pytest.mark.parametrize("kind", KINDS)
def test_fill_viscosity_uses_the_centre_of_mass(kind, phi):
    """fill_viscosity: eta at every bead of a chain; the comoving field relative to the chain's own
    centre of mass (the mean of the bead positions), so it is 1 at the centre and independent of
    where the chain is."""
    alpha, floor = 0.9, 0.05
    rng = np.random.default_rng(1)
    pos = np.cumsum(rng.uniform(-0.1, 0.1, (15, 2)), axis=0) + np.array([2.0, -3.0])
    fp = field_params(1, alpha, phi, floor)[0]
    eta = np.empty(15)
    fill_viscosity(FIELD_KINDS[kind], fp, NO_GRID, 0.0, pos, eta)
    xcm, ycm = pos.mean(axis=0)
    want = eta_by_hand(kind, alpha, phi, floor, pos[:, 0], pos[:, 1], xcm, ycm)
    np.testing.assert_allclose(eta, want, rtol=1e-13, atol=1e-15)
    if kind == "comoving":
        moved = np.empty(15)
        fill_viscosity(COMOVING, fp, NO_GRID, 0.0, pos + np.array([40.0, -25.0]), moved)
        np.testing.assert_allclose(moved, eta, rtol=1e-12)
        assert eta.mean() == pytest.approx(1.0, rel=1e-12)


@pytest.mark.parametrize("phi", DIRECTIONS)
@pytest.mark.parametrize("kind", KINDS)
def test_log_viscosity_at_points(kind, phi):
    alpha, floor = -0.8, 0.1
    pts = _points(2)
    params = field_params(len(pts), alpha, phi, floor)
    got_at = np.array([log_viscosity_at(Field(FIELD_KINDS[kind], params), 0, 0.0, x, y) for x, y in pts])
    want = log_eta_by_hand(kind, alpha, phi, floor, pts[:, 0], pts[:, 1])
    np.testing.assert_allclose(got_at, want, rtol=1e-13, atol=1e-15)
    out = np.empty(len(pts))
    log_viscosity_points(Field(FIELD_KINDS[kind], params), np.arange(len(pts)), np.zeros(len(pts)), pts, out)
    np.testing.assert_allclose(out, want, rtol=1e-13, atol=1e-15)


def test_log_viscosity_points_reads_each_swimmers_record():
    """Point j is evaluated in the field of swimmer idx[j], each with its own direction."""
    phis = np.array([0.0, 2.0, -1.0])
    params = field_params(3, 0.6, 0.0, 0.05)
    params["dx"], params["dy"] = np.cos(phis), np.sin(phis)
    pts = _points(3, 6)
    idx = np.array([2, 0, 1, 1, 2, 0])
    for kind in ("linear", "exponential"):
        out = np.empty(6)
        log_viscosity_points(Field(FIELD_KINDS[kind], params), idx, np.zeros(6), pts, out)
        want = [log_eta_by_hand(kind, 0.6, phis[i], 0.05, x, y) for i, (x, y) in zip(idx, pts)]
        np.testing.assert_allclose(out, want, rtol=1e-13, atol=1e-15)


def test_exponential_log_viscosity_has_no_overflow():
    """ln eta = alpha r . d exactly, far beyond exp's range (alpha r . d = 1e5)."""
    field = Field(EXPONENTIAL, field_params(1, 100.0, math.pi, 0.05))
    assert log_viscosity_at(field, 0, 0.0, -1000.0, 3.0) == pytest.approx(1e5, rel=1e-14)
    out = np.empty((1, 2))
    log_viscosity_grid(field, 0, 0.0,
                       np.array([-1000.0, 1000.0]), np.array([0.0]), 0.0, 0.0, out)
    np.testing.assert_allclose(out[0], [1e5, -1e5], rtol=1e-14)


@pytest.mark.parametrize("phi", DIRECTIONS)
@pytest.mark.parametrize("kind", KINDS)
def test_log_viscosity_grid(kind, phi):
    """out[j, m] = ln eta at (xs[m], ys[j]), a comoving field relative to the given centre, eta
    clipped below at CLIP_ETA where the comoving or linear formula goes below it."""
    alpha, floor = 1.5, 1e-9                      # the linear floor below the clip: the clip shows
    params = field_params(2, alpha, phi, floor)
    xs, ys = np.linspace(-2.0, 2.5, 7), np.linspace(-1.5, 3.0, 5)
    xcm, ycm = 0.4, -0.3
    out = np.empty((ys.size, xs.size))
    log_viscosity_grid(Field(FIELD_KINDS[kind], params), 1, 0.0, xs, ys, xcm, ycm, out)
    gx, gy = np.meshgrid(xs, ys)
    if kind == "exponential":
        want = alpha * (gx * math.cos(phi) + gy * math.sin(phi))
    else:
        want = np.log(np.maximum(CLIP_ETA, eta_by_hand(kind, alpha, phi, floor, gx, gy, xcm, ycm)))
    np.testing.assert_allclose(out, want, rtol=1e-13, atol=1e-14)
    assert CLIP_ETA == 1e-6
